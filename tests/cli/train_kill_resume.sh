#!/usr/bin/env bash
# End to end through the CLI: a training run killed with SIGKILL after a checkpoint, then
# resumed, logs exactly the curve of an uninterrupted run with the same seed.
# Usage: train_kill_resume.sh TEACH_BIN SHARED_DIR CONFIG
set -euo pipefail
teach=$1 shared=$2 config=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# A small dataset of three real clips.
bvh=$shared/data/mocap/bvh
printf 'file\trig\ttext\n%s\tcmu_max\twalk\n%s\tboxing\tboxing\n%s\tdeepmimic_humanoid3d\twalk\n' \
  "$bvh/cmu_cgspeed_max/131_01.bvh" "$bvh/assimp_boxing/Boxing_Toes.bvh" "$bvh/deepmimic/humanoid3d_walk.bvh" > "$work/labels.tsv"
"$teach" prepare --bvh-labels "$work/labels.tsv" --val-percent 0 --out "$work/data.npz" --quiet >/dev/null 2>&1
data=$work/data.npz
common=(--config "$config" --data "$data" --quiet --set steps=24 --set checkpoint_every=8 --set val_every=8
        --set log_every=1 --set batch_size=4 --set model.latent_dim=32 --set model.ff_size=64 --set model.num_layers=1)

"$teach" train "${common[@]}" --out "$work/full" >/dev/null

"$teach" train "${common[@]}" --out "$work/cut" >/dev/null 2>&1 &
pid=$!
# Kill it as soon as the step-16 checkpoint exists (the log then holds steps past 16 or not).
for _ in $(seq 1 600); do
  if [ -f "$work/cut/metrics.jsonl" ] && grep -q '"step":17' "$work/cut/metrics.jsonl" 2>/dev/null; then break; fi
  sleep 0.1
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
ls "$work/cut" | grep -q '^checkpoint.pt$' || { echo "no checkpoint before the kill"; exit 1; }
# No temp file may be left behind by the kill.
if ls -a "$work/cut" | grep -q '\.tmp\.'; then echo "a temp file was left: $(ls -a "$work/cut")"; exit 1; fi

"$teach" train "${common[@]}" --out "$work/cut" --resume >/dev/null

strip() { sed -E 's/,"seconds":[0-9.e+-]+//' "$1"; }
if diff <(strip "$work/full/metrics.jsonl") <(strip "$work/cut/metrics.jsonl") >/dev/null; then
  echo "resumed curve equals the uninterrupted one ($(wc -l < "$work/full/metrics.jsonl") log lines)"
else
  echo "curves differ:"; diff <(strip "$work/full/metrics.jsonl") <(strip "$work/cut/metrics.jsonl") | head -5; exit 1
fi
