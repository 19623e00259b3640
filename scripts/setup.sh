#!/usr/bin/env bash
# Installs the Debian 12 packages closeup builds, tests and runs with.
# Idempotent: packages already present are not touched, and apt is not asked
# anything when nothing is missing. Needs root (or sudo) only to install.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  ocl-icd-opencl-dev opencl-headers pocl-opencl-icd clinfo
  libglfw3-dev libglm-dev libbox2d-dev
  libopenimageio-dev openimageio-tools libfreetype-dev fonts-dejavu-core
  libnifti-dev libnifti2-dev zlib1g-dev libbz2-dev
  nlohmann-json3-dev libgdcm-dev libgdcm-tools libteem-dev libimgui-dev
  libgtest-dev googletest
  xvfb xauth libgl1-mesa-dev libgl1-mesa-dri
  libxrandr-dev  # glfw3native.h (the viewer's GL-sharing handles) includes Xrandr.h
  clang libclang-rt-14-dev
  valgrind  # the fuzz corpora's replay under valgrind (ctest fuzz_valgrind, scripts/fuzz.sh)
  libcairo2-dev poppler-utils  # reports: PDF with cairo, read back by the tests with pdftotext
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libgif-dev  # the cine: MP4 (H.264 via libx264) and GIF
  # Real test data shipped by Debian (no download): DICOM series and single
  # slices in several transfer syntaxes, NRRD + ITK transforms, Colin27 NIfTI.
  python3-pydicom insighttoolkit5-examples mricron-data
  # nibabel's small test volumes (tests/data/standard.nii.gz, 4x5x7): closeup-bench accuracy.
  python3-nibabel
  # closeup-bench accuracy plots its CSVs with matplotlib (Debian python3).
  python3-matplotlib
  # bench/vtk_mip.py: VTK's CPU fixed-point MIP beside the overview's.
  python3-vtk9
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Configure and build (Release, tests on). Re-running only rebuilds what changed.
# CLOSEUP_WERROR=ON (set by .ci/run) makes every warning an error; a user's
# build only warns.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCLOSEUP_WERROR="${CLOSEUP_WERROR:-OFF}" >/dev/null
cmake --build build -j"$(nproc)"
