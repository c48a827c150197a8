#!/usr/bin/env bash
# Live sessions (issue 42): the time of one append of a 2 s action to a session that already
# holds K = 1, 8, 64, 256 actions, for the shipped TEACH model and a paper-size TEACH model
# with random weights (configs/teach_paper.json), 2 threads; the model stage with synthetic
# token features (as bench/run.sh's) and with the real sentence encoder on a new text each time.
# Then the generation of the same K actions in one call, for comparison. Prints a markdown table.
# Usage: bench/bench_session.sh [RUNS]   (BUILD_DIR=... reuses another build; default build-release)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-20}
build=${BUILD_DIR:-build-release}
export TEACH_THREADS=${TEACH_THREADS:-2}
if [ -z "${BUILD_DIR:-}" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DTEACH_BUILD_TESTS=OFF -DTEACH_BUILD_BENCH=ON >/dev/null
  flock /tmp/teach-build.lock cmake --build "$build" -j2 --target bench_core bench_libtorch >/dev/null
fi
core=$build/bench/bench_core
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$build/bench/bench_libtorch" init --config configs/teach_paper.json --out "$out/paper" >/dev/null
ms() { /usr/bin/python3 -c 'import json,sys; d=json.loads(sys.argv[1]); print("%.2f" % (1e3 * d[sys.argv[2]]["median"]))' "$@"; }
echo "| model | K before | append, synthetic tokens (ms, median) | append, USE-Lite on a new text (ms) | decode_actions of K+1 actions, synthetic (ms) |"
echo "|---|---|---|---|---|"
for size in shipped paper; do
  model=models/teach/model.safetensors
  [ $size = paper ] && model=$out/paper/model.safetensors
  for k in 1 8 64 256; do
    syn=$("$core" session --model "$model" --k $k --runs "$runs" --synthetic-text)
    txt=$("$core" session --model "$model" --k $k --runs "$runs")
    gen=$("$core" gen --model "$model" --k $((k + 1)) --runs 5 --synthetic-text)
    echo "| $size | $k | $(ms "$syn" append) | $(ms "$txt" append) | $(ms "$gen" model) |"
  done
done
