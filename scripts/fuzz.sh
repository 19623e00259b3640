#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/) with clang-14 in build-fuzz and runs
# each for N seconds (default 60): `scripts/fuzz.sh [SECONDS] [TARGET...]`.
# Seeds: the committed corpora (fuzz/corpus/<target>), the committed hostile
# corpus (tests/data/hostile) and the real Debian test data (python3-pydicom,
# insighttoolkit5-examples, mricron-data); dictionaries from fuzz/dict.
# Prints runs and runs per second per target. Then replays the committed
# corpora, the hostile files and what this run added to each corpus under
# valgrind (fuzz/valgrind.sh, targets built without libFuzzer in build/),
# which sees writes inside the uninstrumented libraries; with
# FUZZ_VALGRIND=new only what this run added (ctest's fuzz_smoke: its
# fuzz_valgrind entry replays the committed corpora and hostile files).
# Fails (exit 1) on any finding: a crash, sanitizer report, leak, timeout,
# out-of-memory or valgrind error; the input that caused it is kept in
# build-fuzz/findings/.
# Leaks are checked once, when each target exits (LeakSanitizer; a leak in
# our code fails the run, those inside GDCM's decoders and teem on corrupt
# data are suppressed: fuzz/lsan.supp), not after every input that leaks:
# teem and GDCM leak on so many corrupt inputs that libFuzzer's per-input
# leak check made the targets run 8x slower. So that those suppressed leaks
# cannot add up to an out-of-memory in a long run (nrrd_fuzz leaks about
# 7 KB a run: 2.3 GB after 309k runs), each target runs as a series of
# fresh processes of at most FUZZ_CHUNK_RUNS (100000) runs over the growing
# corpus, under a 2.5 GiB RSS limit.
# ASan's quarantine (freed memory kept poisoned to catch use after free) is
# 64 MiB instead of 256: with the larger one every run faults in fresh pages
# and dicom_fuzz runs at about half the speed; valgrind's pass has its own
# free list. FUZZ_ASAN_OPTIONS adds options (e.g. quarantine_size_mb=512).
set -euo pipefail

seconds=${1:-60}
shift || true
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-fuzz
jobs=$(nproc)

mkdir -p "$build"
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCLOSEUP_FUZZ=ON -DCLOSEUP_TESTS=OFF >"$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }

all=(nrrd_fuzz dicom_fuzz dicom_assembly_fuzz transform_fuzz nifti_fuzz session_fuzz)
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for t in "${all[@]}"; do
    # Targets whose sources do not exist yet are left out by fuzz/CMakeLists.txt.
    if grep -q "^$t:" <(cmake --build "$build" --target help 2>/dev/null | sed 's/^\.\.\. //; s/$/:/'); then
      targets+=("$t")
    else
      echo "fuzz: $t not configured (its sources are missing), skipped"
    fi
  done
fi
cmake --build "$build" --target "${targets[@]}" -j"$jobs"

# Seed corpora, rebuilt every run from the files in the tree and on the system.
pydicom=/usr/lib/python3/dist-packages/pydicom/data/test_files
itk=/usr/share/doc/insighttoolkit5-examples/examples/Data
seeds=$build/seeds
rm -rf "$seeds"
mkdir -p "$seeds"/{nrrd_fuzz,dicom_fuzz,dicom_assembly_fuzz,transform_fuzz,nifti_fuzz,session_fuzz}
hostile=$root/tests/data/hostile
cp "$hostile"/nrrd_*.nrrd "$seeds/nrrd_fuzz/"
for h in "$itk"/*.nhdr; do
  [ -f "$h" ] || continue
  raw=$itk/$(sed -n 's/^data file: //p' "$h")
  [ -f "$raw" ] || continue
  # Attached copies (the in-memory fuzzer has no detached files): header, blank line, data.
  { grep -v '^data file:' "$h"; echo; head -c 4096 "$raw"; } >"$seeds/nrrd_fuzz/$(basename "$h" .nhdr).nrrd"
done
printf 'NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 3 2\nspace directions: (0,1.5,0) (-2,0,0) (0,0,3)\nendian: big\nencoding: gzip\nspace origin: (10,-20,30)\n\n' >"$seeds/nrrd_fuzz/gz.nrrd"
head -c 48 /dev/zero | gzip -c >>"$seeds/nrrd_fuzz/gz.nrrd"
printf 'NRRD0005\ntype: float\ndimension: 3\nsizes: 2 2 2\nspacings: 1 2 NaN\nencoding: bzip2\nendian: little\nbyte skip: 4\n\n' >"$seeds/nrrd_fuzz/bz2.nrrd"
head -c 36 /dev/zero | bzip2 -c >>"$seeds/nrrd_fuzz/bz2.nrrd"
printf 'NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\nline skip: 1\n\nskipped\n1 2 3 4 5 6 7 8\n' >"$seeds/nrrd_fuzz/ascii.nrrd"

if [ -d "$pydicom" ]; then
  for f in MR_small.dcm MR_small_implicit.dcm MR_small_bigendian.dcm MR_small_RLE.dcm MR_small_jpeg_ls_lossless.dcm \
           MR_small_jp2klossless.dcm CT_small.dcm JPEG2000.dcm JPGExtended.dcm JPEG-lossy.dcm image_dfl.dcm no_meta.dcm; do
    [ -f "$pydicom/$f" ] && cp "$pydicom/$f" "$seeds/dicom_fuzz/$f"
  done
  ct5n=("$pydicom"/dicomdirtests/98892001/CT5N/*)
  {
    for i in "${!ct5n[@]}"; do
      [ "$i" -gt 0 ] && printf -- '--closeup-next-file--\n'
      cat "${ct5n[$i]}"
    done
  } >"$seeds/dicom_fuzz/ct5n_series"
fi
cp "$hostile"/dicom_*.dcm "$seeds/dicom_fuzz/"
head -c 512 /dev/urandom >"$seeds/dicom_assembly_fuzz/random"
cp "$hostile"/transform_* "$seeds/transform_fuzz/"
[ -f "$itk/IdentityTransform.tfm" ] && cp "$itk/IdentityTransform.tfm" "$seeds/transform_fuzz/"
printf '1 0 0 10\n0 1 0 20\n0 0 1 30\n0 0 0 1\n' >"$seeds/transform_fuzz/plain.txt"
printf '#Insight Transform File V1.0\n#Transform 0\nTransform: CompositeTransform_double_3_3\n#Transform 1\nTransform: Euler3DTransform_double_3_3\nParameters: 0.1 0.2 0.3 1 2 3\nFixedParameters: 1 2 3 0\n#Transform 2\nTransform: VersorRigid3DTransform_double_3_3\nParameters: 0 0 0.5 1 2 3\nFixedParameters: 0 0 0\n' >"$seeds/transform_fuzz/composite.tfm"
# NIfTI seeds: the files as they are, gzip'd and plain (fuzz/nifti_fuzz.cpp reads both from memory).
for f in /usr/share/mricron/templates/JHU-WhiteMatter-labels-2mm.nii.gz "$itk"/KmeansTest_T1UCharRaw.nii.gz; do
  [ -f "$f" ] || continue
  cp "$f" "$seeds/nifti_fuzz/$(basename "$f")"
  (gzip -dc "$f" 2>/dev/null || true) | head -c 65536 >"$seeds/nifti_fuzz/$(basename "$f" .gz)"
done
for f in "$root"/tests/data/*.json "$root"/examples/*.json; do
  [ -f "$f" ] && cp "$f" "$seeds/session_fuzz/"
done
printf '{"closeup_session": 1, "volumes": [{"name": "ct", "path": "ct.nii.gz", "modality": "CT"}], "closeups": [{"kind": "3d", "volumes": ["ct"], "center_mm": [0, 0, 0], "size_mm": 50, "rotation": [1, 0, 0, 0]}]}\n' \
  >"$seeds/session_fuzz/minimal.json"

# The committed corpora seed their targets too.
for t in "${targets[@]}"; do
  [ -d "$root/fuzz/corpus/$t" ] && cp "$root/fuzz/corpus/$t"/* "$seeds/$t/" 2>/dev/null || true
done

dict_of() {
  case $1 in
    dicom_fuzz) echo dicom ;;
    nrrd_fuzz) echo nrrd ;;
    session_fuzz) echo session ;;
    nifti_fuzz) echo nifti ;;
    transform_fuzz) echo transform ;;
  esac
}

status=0
chunk_runs=${FUZZ_CHUNK_RUNS:-100000}
mkdir -p "$build/findings" "$build/new"
for t in "${targets[@]}"; do
  corpus=$build/corpus/$t
  mkdir -p "$corpus"
  before=$(mktemp)
  ls "$corpus" | sort >"$before"
  log=$build/$t.log
  dict=()
  d=$(dict_of "$t")
  [ -n "$d" ] && dict=(-dict="$root/fuzz/dict/$d.dict")
  echo "fuzz: $t for ${seconds}s"
  # In chunks of at most chunk_runs runs (and the time left), each a fresh
  # process over the grown corpus: what the suppressed library leaks
  # accumulates only within one chunk, so a run of any length stays within
  # the RSS limit (one chunk of nrrd_fuzz leaks about 0.7 GiB).
  : >"$log"
  rc=0 runs=0 start=$SECONDS
  set +e
  while [ $rc -eq 0 ] && [ $((SECONDS - start)) -lt "$seconds" ]; do
    ASAN_OPTIONS=detect_leaks=1:quarantine_size_mb=64${FUZZ_ASAN_OPTIONS:+:$FUZZ_ASAN_OPTIONS} \
      LSAN_OPTIONS=suppressions=$root/fuzz/lsan.supp UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      "$build/fuzz/$t" -max_total_time=$((seconds - (SECONDS - start))) -runs=$chunk_runs -timeout=10 \
      -rss_limit_mb=2560 -max_len=65536 -detect_leaks=0 "${dict[@]}" \
      -print_final_stats=1 -artifact_prefix="$build/findings/$t-" "$corpus" "$seeds/$t" >"$log.chunk" 2>&1
    rc=$?
    cat "$log.chunk" >>"$log"
    n=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log.chunk" | tail -1)
    runs=$((runs + ${n:-0}))
  done
  set -e
  rm -f "$log.chunk"
  elapsed=$((SECONDS - start))
  rate=$((runs / (elapsed > 0 ? elapsed : 1)))
  # What this run added to the corpus, for the valgrind pass.
  rm -rf "$build/new/$t"
  mkdir -p "$build/new/$t"
  comm -13 "$before" <(ls "$corpus" | sort) | while read -r f; do cp "$corpus/$f" "$build/new/$t/"; done
  rm -f "$before"
  if [ $rc -ne 0 ]; then
    echo "fuzz: $t FAILED (exit $rc) after $runs runs; see $log and $build/findings/"
    grep -m1 -E 'ERROR: |runtime error|Assertion|deadly signal|out-of-memory|timeout' "$log" || tail -20 "$log"
    status=1
  else
    echo "fuzz: $t ok, $runs runs in ${elapsed}s ($rate runs/s), corpus $(ls "$corpus" | wc -l) inputs" \
         "($(ls "$build/new/$t" | wc -l) new)"
  fi
done

# valgrind over the committed corpora, the hostile files and this run's new
# inputs, through the targets built with the ordinary compiler in build/.
if [ ! -f "$root/build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release >"$build/replay-configure.log" 2>&1 ||
    { cat "$build/replay-configure.log"; exit 1; }
fi
replay=()
for t in nrrd_fuzz dicom_fuzz dicom_assembly_fuzz transform_fuzz nifti_fuzz session_fuzz; do replay+=("${t}_replay"); done
cmake --build "$root/build" --target "${replay[@]}" -j"$jobs" >"$build/replay-build.log" 2>&1 ||
  { tail -30 "$build/replay-build.log"; exit 1; }
only=()
[ "${FUZZ_VALGRIND:-all}" = new ] && only=(--extra-only)
"$root/fuzz/valgrind.sh" "${only[@]}" "$root/build" "$build/new" || status=1
exit $status
