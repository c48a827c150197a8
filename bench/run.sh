#!/usr/bin/env bash
# Builds teach in Release (build-release/) and measures, every case in its own process:
#   - GEMM backends on the TEACH shapes (bench_gemm: teach's kernels, OpenBLAS, BLIS, oneDNN, Eigen);
#   - generation for K = 1..32 actions of 2 s (TEACH and Joint; the shipped models and paper-size
#     models with random weights): the torch-free core by stage (bench_core), the same model on
#     teach-train's LibTorch modules (bench_libtorch) and in PyTorch eager (bench_torch.py, Debian
#     python3-torch), plain and with glibc's allocator tuned as teach tunes its own;
#   - the decoder alone (FLOP/s against the best GEMM peak);
#   - whole processes: `teach --version`, `teach generate` of the README's three actions (npz only),
#     wall time (hyperfine, median of 10) and peak RSS; BASELINE_TEACH=PATH adds an older binary;
#   - one training step (LibTorch, PyTorch).
# Raw numbers: bench/results.jsonl; table: bench/RESULTS.md (make_table.py).
# Usage: bench/run.sh [RUNS]   (BUILD_DIR=... reuses another build)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-10}
build=${BUILD_DIR:-build-release}
export TEACH_THREADS=${TEACH_THREADS:-2}
if [ -z "${BUILD_DIR:-}" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DTEACH_BUILD_TESTS=OFF -DTEACH_BUILD_BENCH=ON >/dev/null
  flock /tmp/teach-build.lock cmake --build "$build" -j2 --target bench_core bench_gemm bench_libtorch teach_cli >/dev/null
fi
core=$build/bench/bench_core lt=$build/bench/bench_libtorch
py=/usr/bin/python3
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
raw=bench/results.jsonl
: > "$raw.tmp"
log() { echo "$1" >> "$raw.tmp"; echo "$1" | cut -c1-160 >&2; }
tag() { "$py" -c 'import json,sys; d=json.loads(sys.argv[1]); d.update(json.loads(sys.argv[2])); print(json.dumps(d))' "$1" "$2"; }
tuned=(env GLIBC_TUNABLES=glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=1073741824)

log "$("$build/bench/bench_gemm" --runs 7 2>/dev/null)"
for size in small paper; do
  for method in teach joint; do
    mkdir -p "$out/$size-$method"
    if [ $size = small ]; then model=models/$method/model.safetensors
    else "$lt" init --config configs/${method}_paper.json --out "$out/$size-$method" >/dev/null; model=$out/$size-$method/model.safetensors; fi
    "$lt" dump --model "$model" --out "$out/$size-$method/weights.npz" >/dev/null
    meta="{\"size\":\"$size\"}"
    log "$(tag "$("$lt" train --model "$model" --runs 5)" "{\"size\":\"$size\",\"impl\":\"libtorch\"}")"
    log "$(tag "$("$py" bench/bench_torch.py train "$out/$size-$method/weights.npz" 16 100 5)" "{\"size\":\"$size\",\"impl\":\"pytorch\"}")"
    for k in 1 2 4 8 16 32; do
      log "$(tag "$("$core" gen --model "$model" --k $k --runs "$runs")" "{\"size\":\"$size\",\"impl\":\"core\"}")"
      log "$(tag "$("$core" gen --model "$model" --k $k --runs "$runs" --synthetic-text)" "{\"size\":\"$size\",\"impl\":\"core\"}")"
      log "$(tag "$("$lt" gen --model "$model" --k $k --runs "$runs")" "{\"size\":\"$size\",\"impl\":\"libtorch\"}")"
      log "$(tag "$("$py" bench/bench_torch.py gen "$out/$size-$method/weights.npz" $method $k "$runs")" "{\"size\":\"$size\",\"impl\":\"pytorch\"}")"
      log "$(tag "$("${tuned[@]}" "$py" bench/bench_torch.py gen "$out/$size-$method/weights.npz" $method $k "$runs")" "{\"size\":\"$size\",\"impl\":\"pytorch_tuned\"}")"
    done
    if [ $method = teach ]; then
      for T in 60 480 1920; do log "$(tag "$("$core" decoder --model "$model" --frames $T --runs 30)" "$meta")"; done
    fi
  done
done

# Whole processes: wall time (hyperfine, warm page cache) and peak RSS (GNU time), median of 10.
procs=("$build/teach")
[ -n "${BASELINE_TEACH:-}" ] && procs+=("$BASELINE_TEACH")
for bin in "${procs[@]}"; do
  label=$([ "$bin" = "$build/teach" ] && echo current || echo baseline)
  model_arg=()
  [ "$label" = baseline ] && model_arg=(--model "$(dirname "$BASELINE_TEACH")/../models/teach/model.pt")
  for case in version generate; do
    if [ $case = version ]; then cmd=("$bin" --version); else cmd=("$bin" generate walk 3 punch/strike 2 walk 3 -f npz -o "$out/proc" --name p "${model_arg[@]}"); fi
    hyperfine -N -w 2 -r 10 --export-json "$out/h.json" "${cmd[*]}" >/dev/null 2>&1
    rss=()
    for _ in $(seq 10); do rss+=("$(/usr/bin/time -f %M "${cmd[@]}" 2>&1 >/dev/null | tail -1)"); done
    log "$("$py" -c 'import json,sys,statistics; h=json.load(open(sys.argv[1]))["results"][0]; r=sorted(int(x) for x in sys.argv[4:]);
print(json.dumps({"mode":"process","case":sys.argv[2],"binary":sys.argv[3],"wall":{"median":h["median"],"min":h["min"],"max":h["max"]},"peak_rss_mb":r[len(r)//2]/1024}))' \
      "$out/h.json" $case $label "${rss[@]}")"
  done
done
mv "$raw.tmp" "$raw"
"$py" bench/make_table.py "$raw" "$build/teach" > bench/RESULTS.md
cat bench/RESULTS.md
