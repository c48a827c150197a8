#!/usr/bin/env bash
# Data-parallel training throughput on this machine: 1 rank x 2 threads, 1 rank x 1 thread and
# 2 ranks x 1 thread (Gloo over 127.0.0.1), the small and the paper TEACH configs, on the
# three-clip dataset of the tests; peak RSS per rank. A few steps each (the first, warm-up,
# is not timed). Writes the "Data-parallel training" section of bench/RESULTS.md.
# Usage: bench/train_ranks.sh [BUILD_DIR] (STEPS_SMALL=20 STEPS_PAPER=6)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build} shared=$(cd "${SHARED:-../shared}" && pwd)  # absolute: the label table lives in a temp folder
small=${STEPS_SMALL:-20} paper=${STEPS_PAPER:-6}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bvh=$shared/data/mocap/bvh
printf 'file\trig\ttext\n%s\tcmu_max\twalk\n%s\tboxing\tboxing\n%s\tdeepmimic_humanoid3d\twalk\n' \
  "$bvh/cmu_cgspeed_max/131_01.bvh" "$bvh/assimp_boxing/Boxing_Toes.bvh" "$bvh/deepmimic/humanoid3d_walk.bvh" > "$work/labels.tsv"
"$build/teach" prepare --bvh-labels "$work/labels.tsv" --val-percent 0 --out "$work/data.npz" --quiet >/dev/null 2>&1
port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
# steps/s from the log's clock, steps 1.. (step 0 warms up).
rate() { python3 -c "import json,sys; r=[json.loads(l) for l in open('$1')]; print((len(r)-2)/(r[-1]['seconds']-r[0]['seconds']))"; }
rows=()
for cfg in small paper; do
  steps=$([ $cfg = small ] && echo "$small" || echo "$paper")
  args=(train --config "configs/teach_$cfg.json" --data "$work/data.npz" --quiet --set steps=$((steps + 1))
        --set log_every=1 --set checkpoint_every=100000 --set val_every=100000)
  batch=$(python3 -c "import json; print(json.load(open('configs/teach_$cfg.json'))['batch_size'])")
  for layout in "1 2" "1 1" "2 1"; do
    read -r ranks threads <<<"$layout"
    out=$work/$cfg-$ranks-$threads p=$(port)
    for ((r = 0; r < ranks; r++)); do
      RANK=$r WORLD_SIZE=$ranks LOCAL_RANK=$r MASTER_ADDR=127.0.0.1 MASTER_PORT=$p TEACH_THREADS=$threads \
        /usr/bin/time -f %M -o "$out.rss$r" "$build/teach-train" "${args[@]}" --out "$out" >/dev/null &
    done
    wait
    sps=$(rate "$out/metrics.jsonl")
    rss=$(cat "$out".rss* | sort -n | tail -1)
    rows+=("$cfg|$ranks|$threads|$sps|$batch|$rss")
    echo "$cfg: $ranks rank(s) x $threads thread(s): $sps steps/s, peak RSS $((rss / 1024)) MiB per rank" >&2
  done
done
{
  echo "<!-- train_ranks begin -->"
  echo "## Data-parallel training (\`bench/train_ranks.sh\`: TEACH, three-clip dataset, Gloo over 127.0.0.1)"
  echo
  echo "Measured $(date +%F) on $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores (shared VM), $small steps small / $paper steps paper after one warm-up step, dropout as configured; the batch is the global one, split over the ranks. Peak RSS is the largest rank's."
  echo
  echo "| config | ranks x threads | steps/s | samples/s | vs 1 x 1 | peak RSS per rank (MiB) |"
  echo "|---|---|---|---|---|---|"
  for row in "${rows[@]}"; do
    IFS='|' read -r cfg ranks threads sps batch rss <<<"$row"
    base=$(for r in "${rows[@]}"; do IFS='|' read -r c k t s _ _ <<<"$r"; if [ "$c|$k|$t" = "$cfg|1|1" ]; then echo "$s"; fi; done)
    python3 -c "print(f'| $cfg | $ranks x $threads | {$sps:.3f} | {$sps * $batch:.2f} | {$sps / $base:.2f}x | {$rss / 1024:.0f} |')"
  done
  echo "<!-- train_ranks end -->"
} > "$work/section.md"
python3 bench/results_section.py train_ranks "$work/section.md" bench/RESULTS.md
cat "$work/section.md"
