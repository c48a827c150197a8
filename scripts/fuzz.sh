#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan, no torch) in build-fuzz/ and runs
# each for SECONDS, one at a time at the lowest priority, from the committed seeds in
# fuzz/corpus/<target>/ plus seeds cut from ../shared at run time (the growing corpus lives in
# build-fuzz/corpus/<target>/).
# Crashes land in build-fuzz/crashes/<target>/; the script exits non-zero if any target found one.
# Usage: scripts/fuzz.sh SECONDS [TARGET...]     (default: every target)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:?usage: scripts/fuzz.sh SECONDS [TARGET...]}
shift
ALL=(bvh npy npz babel dataset tfjs_manifest checkpoint_header prompts safetensors serve_request)
[ $# -gt 0 ] && TARGETS=("$@") || TARGETS=("${ALL[@]}")

# clang's libFuzzer runtime ships in libclang-rt-14-dev on Debian 12.
need=()
for p in clang libclang-rt-14-dev; do
  [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" = "install ok installed" ] || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "fuzz: installing ${need[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

SAN="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
if [ ! -f build-fuzz/CMakeCache.txt ]; then
  CC=clang CXX=clang++ flock /tmp/teach-build.lock cmake -S . -B build-fuzz -DTEACH_TORCH=OFF -DTEACH_PYTHON=OFF -DTEACH_FUZZ=ON -DTEACH_PLUGINS=OFF \
    -DTEACH_BUILD_TESTS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
fi
flock /tmp/teach-build.lock cmake --build build-fuzz -j2 >/dev/null

# Seeds cut from the real corpus in ../shared at run time (never committed): the header and
# first 3 frames of a few BVH clips, the first 2 sequences of the BABEL val file.
shared=../shared/data
if [ -d "$shared/mocap/bvh" ]; then
  mkdir -p build-fuzz/corpus/bvh
  for f in $(find "$shared/mocap/bvh" -name '*.bvh' | sort | head -4); do
    awk '/^Frames:/ {print "Frames: 3"; next} n && NR > n + 3 {exit} {print} /^Frame Time/ {n = NR}' "$f" \
      > "build-fuzz/corpus/bvh/real_$(basename "$(dirname "$f")")_$(basename "$f")"
  done
fi
if [ -f "$shared/babel/babel-teach_val.json" ]; then
  mkdir -p build-fuzz/corpus/babel
  /usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); k=list(d)[:2]; json.dump({x: d[x] for x in k}, open(sys.argv[2], "w"))' \
    "$shared/babel/babel-teach_val.json" build-fuzz/corpus/babel/real_val_first2.json
fi

status=0
for t in "${TARGETS[@]}"; do
  bin=build-fuzz/fuzz/fuzz_$t
  [ -x "$bin" ] || { echo "fuzz: no target $t"; status=1; continue; }
  mkdir -p "build-fuzz/corpus/$t" "build-fuzz/crashes/$t"
  dict=(); [ -f "fuzz/dict/$t.dict" ] && dict=(-dict="fuzz/dict/$t.dict")
  log="build-fuzz/fuzz_$t.log"
  echo "fuzz: $t for ${SECONDS_PER_TARGET}s (log $log)"
  # -fork=1 -ignore_crashes=1: one fuzzing process at a time that keeps going past a crash
  # (each crash is saved under crashes/, then a new job starts from the merged corpus).
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ASAN_OPTIONS=detect_leaks=1 \
    nice -n 19 "$bin" "build-fuzz/corpus/$t" "fuzz/corpus/$t" "${dict[@]}" \
    -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    -max_total_time="$SECONDS_PER_TARGET" -max_len=65536 -rss_limit_mb=2048 -timeout=20 \
    -artifact_prefix="build-fuzz/crashes/$t/" >"$log" 2>&1 || status=1
  # libFuzzer also saves slow-unit-* files there (inputs slower than -report_slow_units): not failures.
  crashes=$(find "build-fuzz/crashes/$t" -type f ! -name 'slow-unit-*' | wc -l)
  # Fork-mode progress lines: "#EXECS: cov: N ft: N corp: N exec/s: N oom/timeout/crash: a/b/c time: Ss ..."
  final=$(grep -aE '^#[0-9]+: cov:' "$log" | tail -1 || true)
  echo "fuzz: $t: ${final:-no progress line, see $log}; crash files: $crashes"
  [ "$crashes" -eq 0 ] || status=1
done
exit $status
