#!/usr/bin/env bash
# The prompt board (issue 40): every prompt of board_prompts.txt x 5 seeds through teach generate,
# one contact sheet per prompt (rows: seeds 0-4, columns: 2 frames a second).
# Usage: scripts/v6/board.sh MODEL OUT_DIR     (teach from $BIN, default build/)
set -euo pipefail
cd "$(dirname "$0")/../.."
model=${1:?usage: scripts/v6/board.sh MODEL OUT_DIR} out=${2:?usage: scripts/v6/board.sh MODEL OUT_DIR}
bin=${BIN:-build}
mkdir -p "$out/mp4"
n=0
while IFS= read -r line; do
  [[ -z "$line" || "$line" == \#* ]] && continue
  n=$((n + 1))
  id=$(printf 'p%02d' "$n")
  eval "args=($line)"
  "$bin/teach" generate "${args[@]}" --model "$model" --samples 5 --formats mp4 \
    --out-dir "$out/mp4" --name "$id" --quiet < /dev/null > /dev/null
  rows=()
  for s in 0 1 2 3 4; do
    ffmpeg -nostdin -loglevel error -y -i "$out/mp4/${id}_sample$s.mp4" \
      -vf "fps=2,crop=iw*0.6:ih*0.85:iw*0.2:0,scale=96:-2,tile=16x1:color=white" -frames:v 1 "$out/mp4/${id}_$s.png"
    rows+=(-i "$out/mp4/${id}_$s.png")
  done
  ffmpeg -nostdin -loglevel error -y "${rows[@]}" -filter_complex "vstack=inputs=5,pad=iw:ih+22:0:22:white,drawtext=text='$id  ${line//\'/}':x=4:y=4:fontsize=14:fontcolor=black" \
    "$out/$id.png"
  echo "$id $line"
done < scripts/v6/board_prompts.txt
echo "wrote $n sheets to $out"
