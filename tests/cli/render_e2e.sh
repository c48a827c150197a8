#!/usr/bin/env bash
# End-to-end test of `teach render`: a result npz written by Debian's numpy (a 2 s walk of a
# stick body, independent of teach's writer) becomes an MP4 (default name), a GIF and an HTML
# viewer; ffprobe checks frames, size and codec. Bad inputs exit non-zero with one line on stderr
# and leave no file. Usage: render_e2e.sh TEACH_BIN SYSTEM_PYTHON
set -euo pipefail
teach="$1"
py="$2"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT

"$py" - "$dir/walk.npz" <<'EOF'
import sys
import numpy as np
T, fps = 60, 30.0
# Rest joints of a simple body in Z-up metres (x: the body's left, -y: forward, z: up).
parents = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
rest = np.array([
    [0, 0, .92], [.07, 0, .83], [-.07, 0, .83], [0, .02, 1.03], [.1, 0, .45], [-.1, 0, .45],
    [0, .01, 1.17], [.09, .04, .06], [-.09, .04, .06], [0, 0, 1.22], [.11, -.08, .01], [-.11, -.08, .01],
    [0, 0, 1.43], [.08, 0, 1.35], [-.08, 0, 1.35], [0, -.03, 1.52], [.17, 0, 1.37], [-.17, 0, 1.37],
    [.2, 0, 1.1], [-.2, 0, 1.1], [.22, -.02, .86], [-.22, -.02, .86]])
joints = np.zeros((T, 22, 3))
for t in range(T):
    ph = 2 * np.pi * t / 30
    j = rest.copy()
    j[:, 1] -= 0.025 * t                       # walk forward
    for k, s in ((4, 1), (7, 1), (10, 1), (5, -1), (8, -1), (11, -1)):
        j[k, 1] -= s * 0.15 * np.sin(ph) * (rest[0, 2] - rest[k, 2])  # legs swing
    for k, s in ((18, -1), (20, -1), (19, 1), (21, 1)):
        j[k, 1] -= s * 0.3 * np.sin(ph) * (rest[16, 2] - rest[k, 2])  # arms swing
    joints[t] = j
rots = np.tile(np.eye(3), (T, 22, 1, 1))
transl = joints[:, 0, :].copy()
np.savez(sys.argv[1], rots=rots, transl=transl, joints=joints,
         texts=np.array(["walk forward", "keep walking and wave"]), lengths=np.array([30, 30], dtype=np.int64),
         fps=np.array(fps))
EOF

probe() { ffprobe -v error -count_frames -select_streams v:0 -show_entries stream="$2" -of csv=p=0 "$1"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

# MP4 next to the npz by default.
"$teach" render "$dir/walk.npz" >"$dir/out.txt"
grep -qx "wrote $dir/walk.mp4" "$dir/out.txt" || fail "no 'wrote' line: $(cat "$dir/out.txt")"
[ "$(probe "$dir/walk.mp4" codec_name,width,height,pix_fmt,nb_read_frames)" = "h264,640,480,yuv420p,60" ] ||
  fail "mp4: $(probe "$dir/walk.mp4" codec_name,width,height,pix_fmt,nb_read_frames)"

# Progress: on a terminal (a pty from util-linux's script) a bar with frames, frames/s and time
# left; with stderr on a file nothing but the closing line.
"$teach" render "$dir/walk.npz" -o "$dir/tty.mp4" 2>"$dir/err.txt" >/dev/null
[ "$(wc -l <"$dir/err.txt")" -eq 1 ] && grep -q '^render: 60 frames' "$dir/err.txt" ||
  fail "stderr off a terminal: $(cat "$dir/err.txt")"
if command -v script >/dev/null; then
  script -qec "'$teach' render '$dir/walk.npz' -o '$dir/tty.mp4'" /dev/null >"$dir/tty.txt" </dev/null
  grep -q 'render tty.mp4 \[#*\.*\] 60/60 [0-9.]*/s ETA 0:00' "$dir/tty.txt" || fail "no progress bar on a terminal: $(cat -v "$dir/tty.txt")"
fi

# GIF of another size.
"$teach" render "$dir/walk.npz" --out "$dir/small.gif" --width 320 --height 240 >/dev/null
[ "$(probe "$dir/small.gif" codec_name,width,height,nb_read_frames)" = "gif,320,240,60" ] ||
  fail "gif: $(probe "$dir/small.gif" codec_name,width,height,nb_read_frames)"

# The HTML viewer: three.js inlined, the prompts and 60 frames of joints embedded.
"$teach" render "$dir/walk.npz" -o "$dir/walk.html" >/dev/null
grep -q 'const THREE = (function ()' "$dir/walk.html" || fail "html: three.js not inlined"
grep -q '"texts":\["walk forward","keep walking and wave"\]' "$dir/walk.html" || fail "html: prompts missing"
grep -q '"frames":60' "$dir/walk.html" || fail "html: frame count missing"
if grep -q 'src="http' "$dir/walk.html"; then fail "html: external script"; fi

# Failures: one line on stderr, non-zero exit, no new file.
check_error() {  # expected-message args...
  local want="$1"; shift
  local before; before="$(ls -a "$dir" | grep -v '^err.txt$')"
  if "$teach" render "$@" >/dev/null 2>"$dir/err.txt"; then fail "no error for: $*"; fi
  [ "$(wc -l <"$dir/err.txt")" -eq 1 ] || fail "not one line for $*: $(cat "$dir/err.txt")"
  grep -q -- "$want" "$dir/err.txt" || fail "for $*: wanted '$want', got: $(cat "$dir/err.txt")"
  [ "$(ls -a "$dir" | grep -v '^err.txt$')" = "$before" ] || fail "a failed render left files: $*"
}
check_error "no-such.npz" "$dir/no-such.npz"
check_error "must end in .mp4, .gif or .html" "$dir/walk.npz" --out "$dir/walk.avi"
check_error "161x480" "$dir/walk.npz" --out "$dir/odd.mp4" --width 161
printf 'not a zip' >"$dir/junk.npz"
check_error "junk.npz" "$dir/junk.npz" --out "$dir/junk.mp4"
"$py" -c "import numpy as np, sys; np.savez(sys.argv[1], rots=np.zeros((5, 22, 3, 3)))" "$dir/partial.npz"
check_error "missing 'transl'" "$dir/partial.npz" --out "$dir/partial.gif"
echo "render e2e ok: mp4, gif and html from a numpy-written npz; a progress bar on a terminal only; 5 bad inputs rejected"
