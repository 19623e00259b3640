#!/usr/bin/env bash
# valgrind over every committed fuzz corpus (fuzz/corpus/<target>/) and the
# hostile files of each target, replayed by the targets built without
# libFuzzer (fuzz/replay.cmake: BUILD/fuzz-replay/<target>_replay). valgrind
# sees invalid reads and writes and uses of uninitialised memory inside the
# uninstrumented libraries (GDCM and its codecs, teem, niftilib, zlib) that
# the fuzz build's AddressSanitizer cannot (a write inside GDCM's codecs,
# for one). `fuzz/valgrind.sh [--extra-only] BUILD [DIR...]`: extra
# folders are replayed by every target they are named after
# (DIR/<target>/); with --extra-only, only those folders (scripts/fuzz.sh
# under ctest: the fuzz_valgrind entry replays the committed corpora and the
# hostile files in the same run). Fails (exit 1) on the first error, printing
# valgrind's report; a missing valgrind or replay binary is an error, not a
# skip.
set -euo pipefail

extra_only=0
if [ "${1:-}" = --extra-only ]; then
  extra_only=1
  shift
fi
build=${1:?usage: fuzz/valgrind.sh [--extra-only] BUILD_DIR [EXTRA_CORPUS_ROOT...]}
shift
extra=("$@")
root=$(cd "$(dirname "$0")/.." && pwd)
command -v valgrind >/dev/null || { echo "fuzz/valgrind.sh: valgrind is not installed (scripts/setup.sh installs it)" >&2; exit 1; }

hostile=$root/tests/data/hostile
status=0
for t in nrrd_fuzz dicom_fuzz dicom_assembly_fuzz transform_fuzz nifti_fuzz session_fuzz; do
  bin=$build/fuzz-replay/${t}_replay
  [ -x "$bin" ] || { echo "fuzz/valgrind.sh: $bin is missing (build the ${t}_replay target)" >&2; exit 1; }
  inputs=()
  if [ $extra_only -eq 0 ]; then
    [ -d "$root/fuzz/corpus/$t" ] && inputs+=("$root/fuzz/corpus/$t")
    case $t in
      nrrd_fuzz) inputs+=("$hostile"/nrrd_*.nrrd) ;;
      dicom_fuzz) inputs+=("$hostile"/dicom_*.dcm) ;;
      transform_fuzz) inputs+=("$hostile"/transform_*) ;;
    esac
  fi
  for e in "${extra[@]}"; do [ -n "$(ls -A "$e/$t" 2>/dev/null)" ] && inputs+=("$e/$t"); done
  if [ ${#inputs[@]} -eq 0 ]; then
    [ $extra_only -eq 1 ] && echo "valgrind: $t has no new inputs"
    continue
  fi
  log=$(mktemp)
  start=$(date +%s)
  # --error-exitcode: any error valgrind reports fails the run, leaks aside
  # (GDCM and teem leak on corrupt data; the fuzz build's LeakSanitizer
  # checks our own code).
  if valgrind -q --error-exitcode=99 --leak-check=no --track-origins=no "$bin" "${inputs[@]}" >"$log" 2>&1; then
    echo "valgrind: $t clean, $(sed -n 's/^replayed \([0-9]*\) inputs$/\1/p' "$log") inputs in $(($(date +%s) - start)) s"
  else
    echo "valgrind: $t FAILED"
    grep -v '^replayed' "$log" | grep -E '^==[0-9]+==' | head -40
    status=1
  fi
  rm -f "$log"
done
exit $status
