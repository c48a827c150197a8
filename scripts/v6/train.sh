#!/usr/bin/env bash
# Rebuilds models v6 (issue 40) from the shared corpus: labels, dataset, then TEACH trained in
# stages of 1,000 steps (exact --resume), a model file kept at each stage for the behaviour suite.
# Usage: scripts/v6/train.sh OUT_DIR [CONFIG] [STEPS_MAX]   (1 thread; binaries from $BIN, default build/,
# so that a copy keeps a long run on one build while build/ changes; PREPARE_ARGS adds options to
# teach prepare, e.g. PREPARE_ARGS="--min-share 0.05")
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: scripts/v6/train.sh OUT_DIR [CONFIG] [STEPS_MAX]}
config=${2:-configs/teach_v6.json}
max=${3:-6000}
D=../shared/data
bin=${BIN:-build}
mkdir -p "$out"
if [ ! -f "$out/v6.npz" ]; then
  "$bin/teach" label --bvh-labels $D/mocap/labels.tsv --bvh-labels $D/mocap_extra/labels.tsv \
    --bvh-labels $D/mocap_more/labels.tsv --human $D/mocap_more/segments.tsv \
    --check $D/babel/babel_val_segments_on_shared_bvh.tsv --check data/labels/hand_labels.tsv --out "$out/segments.tsv" --report "$out/labels.md" --quiet
  cmp "$out/segments.tsv" data/labels/segments.tsv || { echo "the labels differ from data/labels/segments.tsv" >&2; exit 1; }
  "$bin/teach" prepare --bvh-labels $D/mocap/labels.tsv --bvh-labels $D/mocap_extra/labels.tsv \
    --bvh-labels $D/mocap_more/labels.tsv --segments data/labels/segments.tsv --paraphrases data/labels/paraphrases.tsv \
    --mirror --split time --window-start left-foot-strike ${PREPARE_ARGS:-} --quiet --out "$out/v6.npz"
fi
export TEACH_THREADS=${TEACH_THREADS:-1}
for ((s = 1000; s <= max; s += 1000)); do
  [ -f "$out/model_$s.safetensors" ] && continue
  resume=()
  [ -f "$out/run/checkpoint.pt" ] && resume=(--resume)
  "$bin/teach-train" train --config "$config" --set steps=$s --data "$out/v6.npz" --out "$out/run" --quiet "${resume[@]}"
  cp "$out/run/model.safetensors" "$out/model_$s.safetensors"
  echo "done $s $(date +%T)"
done
