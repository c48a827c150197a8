#!/usr/bin/env bash
# One contact sheet of a prompt under two models (issue 40's renders in docs/images): row 1
# model A, row 2 model B, seed 0, 2 frames a second, labelled.
# Usage: scripts/v6/compare.sh OUT.png NAME_A=MODEL_A NAME_B=MODEL_B TEXT SECONDS [TEXT SECONDS ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
out=$1 a=$2 b=$3
shift 3
bin=${BIN:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
rows=()
for m in "$a" "$b"; do
  name=${m%%=*} model=${m#*=}
  "$bin/teach" generate "$@" --model "$model" --seed 0 --formats mp4 --out-dir "$tmp" --name "$name" --quiet < /dev/null > /dev/null
  ffmpeg -nostdin -loglevel error -y -i "$tmp/$name.mp4" \
    -vf "fps=2,crop=iw*0.6:ih*0.85:iw*0.2:0,scale=150:-2,tile=16x1:color=white,pad=iw+90:ih:90:0:white,drawtext=text='$name':x=6:y=(h-th)/2:fontsize=20:fontcolor=black" \
    -frames:v 1 "$tmp/$name.png"
  rows+=(-i "$tmp/$name.png")
done
title=$(printf '"%s" %s  ' "$@" | sed "s/'//g")
ffmpeg -nostdin -loglevel error -y "${rows[@]}" \
  -filter_complex "vstack=inputs=2,pad=iw:ih+26:0:26:white,drawtext=text='${title//:/\\:}':x=6:y=5:fontsize=16:fontcolor=black" "$out"
echo "wrote $out"
