#!/usr/bin/env bash
# Files appear atomically: a writer SIGKILLed in the middle of a write leaves the previous file
# at the destination intact (never a partial one), its temp file ".<name>.tmp.<pid>.<n>" is the
# only trace, and the next write of that destination removes the orphan.
#  1. atomic_write_helper (teach::write_file_atomic_via, 64 MiB written slowly) killed mid-write;
#  2. the product: `teach render` of a long motion to MP4 killed while ffmpeg writes the video.
# Usage: atomic_kill.sh TEACH_BIN HELPER_BIN SYSTEM_PYTHON
set -euo pipefail
teach=$1 helper=$2 py=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
sum() { sha256sum "$1" | cut -d' ' -f1; }
temps() { (cd "$dir" && ls -A | grep -E "^\.$1\.tmp\.[0-9]+\.[0-9]+$" || true); }

# ---- 1. the atomic writer itself
printf 'the previous file\n' >"$dir/big.bin"
before=$(sum "$dir/big.bin")
"$helper" "$dir/big.bin" 64 100 >"$dir/helper.out" &
pid=$!
for _ in $(seq 200); do grep -q writing "$dir/helper.out" 2>/dev/null && break; sleep 0.05; done
sleep 0.5
kill -9 "$pid"
wait "$pid" 2>/dev/null || true
[ "$(sum "$dir/big.bin")" = "$before" ] || { echo "FAIL: big.bin changed after the kill"; exit 1; }
left=$(temps big.bin)
[ -n "$left" ] || { echo "FAIL: the killed writer left no temp file (was it killed mid-write?)"; exit 1; }
echo "helper killed mid-write: big.bin intact ($(wc -c <"$dir/big.bin") bytes, old content); left: $left ($(wc -c <"$dir/$left") bytes, pid $pid)"
"$helper" "$dir/big.bin" 2 0 >/dev/null
[ "$(wc -c <"$dir/big.bin")" -eq $((2 << 20)) ] || { echo "FAIL: the next write did not land"; exit 1; }
[ -z "$(temps big.bin)" ] || { echo "FAIL: the next write left $(temps big.bin)"; exit 1; }
echo "next write: big.bin new (2 MiB), orphaned temp removed"

# ---- 2. teach render killed while writing the video
"$py" - "$dir" <<'PY'
import sys, numpy as np
def result(path, T):
    joints = np.zeros((T, 22, 3))
    joints[:, :, 2] = np.linspace(0.1, 1.6, 22)
    joints[:, :, 0] = np.sin(np.arange(T) / 10.0)[:, None] * 0.3
    np.savez(path, rots=np.tile(np.eye(3), (T, 22, 1, 1)), transl=joints[:, 0].copy(), joints=joints,
             texts=np.array(["walk"]), lengths=np.array([T], dtype=np.int64), fps=np.array(30.0))
result(sys.argv[1] + "/short.npz", 20)
result(sys.argv[1] + "/long.npz", 3600)
PY
"$teach" render "$dir/short.npz" -o "$dir/out.mp4" >/dev/null
before=$(sum "$dir/out.mp4")
"$teach" render "$dir/long.npz" -o "$dir/out.mp4" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 600); do
  t=$(temps out.mp4)
  [ -n "$t" ] && [ "$(wc -c <"$dir/$t" 2>/dev/null || echo 0)" -gt 100000 ] && break
  sleep 0.05
done
kill -9 "$pid"
wait "$pid" 2>/dev/null || true
sleep 1  # ffmpeg (the child) sees its input end and exits
[ "$(sum "$dir/out.mp4")" = "$before" ] || { echo "FAIL: out.mp4 changed after the kill"; exit 1; }
ffprobe -v error "$dir/out.mp4" || { echo "FAIL: out.mp4 is not a valid video after the kill"; exit 1; }
left=$(temps out.mp4)
[ -n "$left" ] || { echo "FAIL: render finished before the kill; nothing was tested"; exit 1; }
echo "teach render killed mid-write: out.mp4 intact (the 20-frame video, valid); left: $left ($(wc -c <"$dir/$left") bytes)"
"$teach" render "$dir/short.npz" -o "$dir/out.mp4" >/dev/null
[ -z "$(temps out.mp4)" ] || { echo "FAIL: the next render left $(temps out.mp4)"; exit 1; }
echo "next render: out.mp4 rewritten, orphaned temp removed"
echo "atomic writes under SIGKILL: ok"
