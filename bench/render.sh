#!/usr/bin/env bash
# Measures video rendering on the 64 s example (16 actions of 4 s, 1,920 frames of 640x480 at
# 30 fps; `teach generate --mean`, so every run renders the same motion):
#   - `teach render` of the MP4, wall and CPU time (user + sys, ffmpeg included), median of RUNS;
#     BASELINE_TEACH=PATH (a teach binary with its libteach_media.so beside it) adds an older one;
#   - drawing alone (ffmpeg replaced by a reader that discards the frames) and encoding alone
#     (Debian's ffmpeg on the same frames, read from a file in /dev/shm);
#   - libx264 settings on those frames: time, size and SSIM against the drawn frames;
#   - with BASELINE_TEACH, the frames against the baseline's, pixel by pixel (bench/pixel_diff.py).
# Raw numbers: bench/render_results.jsonl; the "Video rendering" section of bench/RESULTS.md is
# rewritten from them (make_table.py --render). Usage: bench/render.sh [RUNS]  (BUILD_DIR=build)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
build=${BUILD_DIR:-build}
teach=$build/teach
py=/usr/bin/python3
out=$(mktemp -d)
shm=$(mktemp -d /dev/shm/teach-render-bench.XXXXXX)
trap 'rm -rf "$out" "$shm"' EXIT
raw=bench/render_results.jsonl
: > "$raw.tmp"
log() { echo "$1" >> "$raw.tmp"; echo "$1" | cut -c1-160 >&2; }

acts=(walk jump punch/strike dance "slow walk" swordplay "stealthy walk" "bend over, scoop up, rise, lift arm")
args=()
for a in "${acts[@]}" "${acts[@]}"; do args+=("$a" 4); done
"$teach" generate "${args[@]}" --mean -f npz -o "$out" --name r64 >/dev/null 2>&1
npz=$out/r64.npz

# A stand-in for ffmpeg: keeps the frames in $RAW_OUT (or discards them) and fails, so that
# teach renders no file.
mkdir -p "$out/fake"
printf '#!/bin/sh\nif [ -n "$RAW_OUT" ]; then cat > "$RAW_OUT"; else cat > /dev/null; fi\nexit 1\n' > "$out/fake/ffmpeg"
chmod +x "$out/fake/ffmpeg"

# seconds (wall, cpu) of a command, median of $runs: prints {"wall":..,"cpu":..}
timed() {
  local w=() c=()
  for _ in $(seq "$runs"); do
    /usr/bin/time -o "$out/time.txt" -f "%e %U %S" "$@" >/dev/null 2>&1 || true
    read -r a b s <<<"$(tail -1 "$out/time.txt")"
    w+=("$a"); c+=("$(echo "$b + $s" | bc)")
  done
  "$py" -c 'import json,sys,statistics as st; n=len(sys.argv)//2; w=[float(x) for x in sys.argv[1:n+1]]; c=[float(x) for x in sys.argv[n+1:]]
print(json.dumps({"wall":st.median(w),"wall_min":min(w),"cpu":st.median(c)}))' "${w[@]}" "${c[@]}"
}

# The settings src/plugins/media/video_cairo.cpp passes to libx264 (kX264).
chosen="-preset superfast -crf 18 -x264-params rc-lookahead=10:mbtree=1"
bins=("$teach")
[ -n "${BASELINE_TEACH:-}" ] && bins+=("$BASELINE_TEACH")
for bin in "${bins[@]}"; do
  label=$([ "$bin" = "$teach" ] && echo current || echo baseline)
  encoder=$([ "$label" = current ] && echo "$chosen" || echo "-preset medium -crf 18")
  # Whole render (wall, CPU), then drawing alone, then the frames kept for encoding alone.
  render=$(timed "$bin" render "$npz" -o "$out/$label.mp4")
  draw=$(PATH="$out/fake:$PATH" timed "$bin" render "$npz" -o "$out/x.mp4")
  RAW_OUT="$shm/$label.raw" PATH="$out/fake:$PATH" "$bin" render "$npz" -o "$out/x.mp4" >/dev/null 2>&1 || true
  size=$(stat -c %s "$out/$label.mp4")
  log "{\"mode\":\"render\",\"binary\":\"$label\",\"encoder\":\"$encoder\",\"frames\":1920,\"render\":$render,\"draw\":$draw,\"mp4_bytes\":$size,\"pipe_bytes\":$(stat -c %s "$shm/$label.raw")}"
done

# The frames against the baseline's, pixel by pixel: both as BGRA (the baseline pipes BGRA for
# MP4; the current one for GIF, whose palette pass the stand-in lets through).
if [ -n "${BASELINE_TEACH:-}" ]; then
  mkdir -p "$out/fake_gif"
  printf '#!/bin/sh\ncase "$*" in *palettegen*) cat > /dev/null; exit 0;; esac\ncat > "$RAW_OUT"; exit 1\n' \
    > "$out/fake_gif/ffmpeg"
  chmod +x "$out/fake_gif/ffmpeg"
  RAW_OUT="$out/baseline.bgra" PATH="$out/fake:$PATH" "$BASELINE_TEACH" render "$npz" -o "$out/x.mp4" >/dev/null 2>&1 || true
  RAW_OUT="$out/current.bgra" PATH="$out/fake_gif:$PATH" "$teach" render "$npz" -o "$out/x.gif" >/dev/null 2>&1 || true
  log "$("$py" bench/pixel_diff.py "$out/baseline.bgra" "$out/current.bgra" 640 480)"
  rm -f "$out/baseline.bgra" "$out/current.bgra"
fi

# Encoder settings on the current binary's frames (yuv420p as it pipes them; the baseline piped BGRA).
frames=$shm/current.raw
in=(-hide_banner -loglevel error -y -f rawvideo -pix_fmt yuv420p -s 640x480 -framerate 30 -i "$frames" -an)
enc() {  # name, x264 options...
  local name=$1; shift
  local t
  t=$(timed ffmpeg "${in[@]}" -c:v libx264 "$@" -pix_fmt yuv420p -movflags +faststart -f mp4 "$out/e.mp4")
  local ssim
  ssim=$(ffmpeg -hide_banner -f rawvideo -pix_fmt yuv420p -s 640x480 -framerate 30 -i "$frames" -i "$out/e.mp4" \
    -lavfi "[0:v][1:v]ssim" -f null - 2>&1 | grep -o "All:[0-9.]*" | cut -d: -f2)
  log "{\"mode\":\"encoder\",\"setting\":\"$name\",\"time\":$t,\"bytes\":$(stat -c %s "$out/e.mp4"),\"ssim\":$ssim}"
}
enc "-preset medium -crf 18 (before)" -preset medium -crf 18
enc "-preset fast -crf 18" -preset fast -crf 18
enc "-preset veryfast -crf 18" -preset veryfast -crf 18
enc "-preset superfast -crf 18" -preset superfast -crf 18
enc "-preset superfast -crf 18 -x264-params rc-lookahead=10:mbtree=1" -preset superfast -crf 18 -x264-params rc-lookahead=10:mbtree=1
enc "-preset superfast -crf 20 -x264-params rc-lookahead=10:mbtree=1" -preset superfast -crf 20 -x264-params rc-lookahead=10:mbtree=1
enc "-preset ultrafast -crf 18" -preset ultrafast -crf 18
enc "-preset superfast -crf 18 -x264-params rc-lookahead=5:mbtree=1" -preset superfast -crf 18 -x264-params rc-lookahead=5:mbtree=1
enc "-preset superfast -tune animation -crf 18 -x264-params rc-lookahead=10:mbtree=1" -preset superfast -tune animation -crf 18 -x264-params rc-lookahead=10:mbtree=1

mv "$raw.tmp" "$raw"
section=$("$py" bench/make_table.py --render "$raw")
"$py" - bench/RESULTS.md "$section" <<'EOF'
import re, sys
path, section = sys.argv[1], sys.argv[2].rstrip("\n") + "\n"
text = open(path).read()
m = re.search(r"^## Video rendering.*?(?=^## |^<!-- |\Z)", text, flags=re.S | re.M)  # up to the next section or marker
text = text[:m.start()] + section + "\n" + text[m.end():] if m else text.rstrip("\n") + "\n\n" + section
open(path, "w").write(text)
EOF
echo "$section"
