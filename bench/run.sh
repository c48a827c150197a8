#!/usr/bin/env bash
# Builds teach in Release (build-release/) and measures: a GEMM peak, generation latency by
# stage for K = 1..32 actions of 2 s (TEACH and Joint; the shipped models and the paper-size
# configs with random weights), the same model in PyTorch eager (Debian python3-torch), and one
# training step; then writes bench/RESULTS.md. Every case runs in its own process so that its
# peak RSS is its own. Usage: bench/run.sh [RUNS]   (BUILD_DIR=... reuses another build)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-10}
build=${BUILD_DIR:-build-release}
export TEACH_THREADS=${TEACH_THREADS:-2}
if [ -z "${BUILD_DIR:-}" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DTEACH_BUILD_TESTS=OFF -DTEACH_BUILD_BENCH=ON >/dev/null
  flock /tmp/teach-build.lock cmake --build "$build" -j2 --target bench_generate teach_cli >/dev/null
fi
bin=$build/bench/bench_generate
py=/usr/bin/python3
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
raw=bench/results.jsonl
: > "$raw.tmp"
log() { echo "$1" >> "$raw.tmp"; echo "$1" | cut -c1-150 >&2; }
tag() { "$py" -c 'import json,sys; d=json.loads(sys.argv[1]); d.update(json.loads(sys.argv[2])); print(json.dumps(d))' "$1" "$2"; }

"$build/teach" prepare --bvh-labels ../shared/data/mocap/labels.tsv --out "$out/ds.npz" >/dev/null 2>&1
log "$(tag "$("$bin" gemm)" '{}')"
for size in small paper; do
  for method in teach joint; do
    if [ $size = small ]; then src=(--model models/$method/model.pt); else src=(--config configs/${method}_paper.json); fi
    mkdir -p "$out/$size-$method"
    log "$(tag "$("$bin" train "${src[@]}" --runs 5 --dump "$out/$size-$method")" "{\"size\":\"$size\",\"impl\":\"cpp\"}")"
    log "$(tag "$("$py" bench/bench_torch.py train "$out/$size-$method/weights.npz" 16 100 5)" "{\"size\":\"$size\",\"impl\":\"pytorch\"}")"
    for k in 1 2 4 8 16 32; do
      log "$(tag "$("$bin" gen "${src[@]}" --k $k --runs "$runs")" "{\"size\":\"$size\",\"impl\":\"cpp\"}")"
      log "$(tag "$("$bin" gen "${src[@]}" --k $k --runs "$runs" --synthetic-text)" "{\"size\":\"$size\",\"impl\":\"cpp\"}")"
      log "$(tag "$("$py" bench/bench_torch.py gen "$out/$size-$method/weights.npz" $method $k "$runs")" "{\"size\":\"$size\",\"impl\":\"pytorch\"}")"
      # PyTorch with the allocator settings teach applies itself (runtime.cpp), for a fair reading.
      log "$(tag "$(GLIBC_TUNABLES=glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=1073741824 \
                "$py" bench/bench_torch.py gen "$out/$size-$method/weights.npz" $method $k "$runs")" "{\"size\":\"$size\",\"impl\":\"pytorch_tuned\"}")"
    done
  done
done
# Oversubscription: eval generates pairs on 2 workers x 1 torch thread (default) or 1 x 2.
for jobs in 1 2; do
  t0=$(date +%s.%N)
  "$build/teach" eval --data "$out/ds.npz" --model teach=models/teach/model.pt --max-pairs 30 --faith-texts 0 --jobs $jobs >/dev/null 2>&1
  log "{\"mode\":\"eval\",\"jobs\":$jobs,\"seconds\":$(echo "$(date +%s.%N) - $t0" | bc)}"
done
mv "$raw.tmp" "$raw"
"$py" bench/make_table.py "$raw" "$build/teach" > bench/RESULTS.md
cat bench/RESULTS.md
