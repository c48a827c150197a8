#!/usr/bin/env bash
# Memory per rank of training on the shipped corpus and on a BABEL-sized one (the corpus
# repeated to BABEL's 43.5 hours with bench_dataset repeat), 1 rank and 2 ranks x 1 thread (Gloo
# over 127.0.0.1), TEACH small config, a few steps: peak RSS of every rank (GNU time) and the
# whole run's wall time (start-up included: loading, the travel frame's statistics). The frames
# stay in the dataset file (shared page cache, not counted in RSS). BASELINE_TRAIN=PATH adds the
# rows of another teach-train (one that holds the corpus in memory), labelled BASELINE_NAME
# (default "baseline"); its 2-rank rows are skipped
# when two of its 1-rank peaks would not fit in 80 % of this machine's memory.
# Writes the "Training memory" section of bench/RESULTS.md.
# Usage: bench/train_memory.sh [BUILD_DIR] [DATASET]   (REPEAT=62 STEPS=3)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build} data=${2:-out/v2_time.npz} repeat=${REPEAT:-62} steps=${STEPS:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "corpora: $data x1 and x$repeat (bench_dataset repeat)" >&2
"$build/bench/bench_dataset" repeat "$data" 1 "$work/x1.npz" > "$work/x1.json"
"$build/bench/bench_dataset" repeat "$data" "$repeat" "$work/big.npz" > "$work/big.json"
port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
mem_kb=$(awk '/MemTotal/ {print $2}' /proc/meminfo)
args=(train --config configs/teach_small.json --quiet --set steps="$steps" --set log_every=1
      --set checkpoint_every=100000 --set val_every=100000)
rows=()
run() {  # label binary corpus ranks
  local label=$1 bin=$2 corpus=$3 ranks=$4 out="$work/${1// /_}-$3-$4" p t0 t1 r
  p=$(port) t0=$(date +%s.%N)
  for ((r = 0; r < ranks; r++)); do
    RANK=$r WORLD_SIZE=$ranks LOCAL_RANK=$r MASTER_ADDR=127.0.0.1 MASTER_PORT=$p TEACH_THREADS=1 \
      /usr/bin/time -f %M -o "$out.rss$r" "$bin" "${args[@]}" --data "$work/$corpus.npz" --out "$out" >/dev/null &
  done
  wait
  t1=$(date +%s.%N)
  local peak; peak=$(cat "$out".rss* | sort -n | tail -1)
  rows+=("$label|$corpus|$ranks|$peak|$(python3 -c "print(f'{$t1 - $t0:.1f}')")")
  echo "$label, $corpus, $ranks rank(s): peak RSS $((peak / 1024)) MiB per rank" >&2
  last_peak=$peak
}
for corpus in x1 big; do
  for ranks in 1 2; do run current "$build/teach-train" "$corpus" "$ranks"; done
  if [ -n "${BASELINE_TRAIN:-}" ]; then
    base=${BASELINE_NAME:-baseline}
    run "$base" "$BASELINE_TRAIN" "$corpus" 1
    if ((last_peak * 2 < mem_kb * 8 / 10)); then
      run "$base" "$BASELINE_TRAIN" "$corpus" 2
    else
      rows+=("$base|$corpus|2|skipped|")
    fi
  fi
done
frames() { python3 -c "import json; d=json.load(open('$1')); print(d['frames'], d['pairs'], d['clips'])"; }
read -r f1 p1 c1 <<<"$(frames "$work/x1.json")"
read -r fb pb cb <<<"$(frames "$work/big.json")"
size() { python3 -c "import os; print(f'{os.path.getsize(\"$1\") / 2**30:.2f}')"; }
{
  echo "<!-- train_memory begin -->"
  echo "## Training memory (\`bench/train_memory.sh\`: TEACH small config, $steps steps, 1 thread per rank)"
  echo
  echo "Measured $(date +%F) on $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $((mem_kb / 1024 / 1024)) GiB. Corpora: the shipped one (\`$data\`: $c1 clips, $f1 frames = $(python3 -c "print(f'{$f1 / 30 / 3600:.2f}')") h, $p1 pairs; file $(size "$work/x1.npz") GiB) and it repeated $repeat times ($cb clips, $fb frames = $(python3 -c "print(f'{$fb / 30 / 3600:.1f}')") h like BABEL's 43.5 h, $pb pairs (BABEL has ~29k); file $(size "$work/big.npz") GiB). Peak RSS per rank is the largest rank's; the frames read in place sit in the page cache, once for all ranks, and are not counted. Wall: the whole run, start-up included."
  echo
  echo "| build | corpus | ranks | peak RSS per rank (MiB) | wall (s) |"
  echo "|---|---|---|---|---|"
  for row in "${rows[@]}"; do
    IFS='|' read -r label corpus ranks peak wall <<<"$row"
    name=$([ "$corpus" = x1 ] && echo "shipped" || echo "BABEL-sized (x$repeat)")
    if [ "$peak" = skipped ]; then
      echo "| $label | $name | $ranks | not run: two 1-rank peaks exceed 80 % of memory | |"
    else
      echo "| $label | $name | $ranks | $((peak / 1024)) | $wall |"
    fi
  done
  echo "<!-- train_memory end -->"
} > "$work/section.md"
python3 bench/results_section.py train_memory "$work/section.md" bench/RESULTS.md
cat "$work/section.md"
