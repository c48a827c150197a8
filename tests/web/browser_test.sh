#!/usr/bin/env bash
# ctest web.browser: `teach web-export` into a temp folder, served by a static server on
# 127.0.0.1 (python3 -m http.server), then browser_test.mjs in headless Chromium (type jump 3 s
# and walk 2 s, Generate, play, joints equal native within 1e-3 m, BVH download); the downloaded
# BVH is read with teach's own BVH reader and its positions compared with the native joints.
# Usage: browser_test.sh TEACH_BIN WEB_REFERENCE_BIN SOURCE_DIR [SCREENSHOT.png]
set -euo pipefail
teach=$1 reference=$2 src=$3
work=$(mktemp -d)
shot=${4:-$work/site.png}
server=""
trap '[ -n "$server" ] && kill "$server" 2>/dev/null; rm -rf "$work"' EXIT
"$teach" web-export "$work/site" | tail -1
python3 -u -m http.server 0 --bind 127.0.0.1 --directory "$work/site" >"$work/http.log" 2>&1 &
server=$!
for _ in $(seq 100); do grep -q "port [0-9]" "$work/http.log" && break; sleep 0.1; done
port=$(grep -o 'port [0-9]*' "$work/http.log" | head -1 | grep -o '[0-9]*$')
[ -n "$port" ] || { echo "the static server did not start"; cat "$work/http.log"; exit 1; }
echo '{"sequences": [{"actions": [{"text": "jump", "seconds": 3}, {"text": "walk", "seconds": 2}], "seed": 0}]}' >"$work/state.json"
echo '[]' >"$work/none.json"
"$reference" "$work/state.json" "$work/none.json" >"$work/native.json"
mkdir -p "$work/dl"
timeout 170 node "$src/tests/web/browser_test.mjs" "$port" "$shot" "$work/dl" "$work/native.json" 1e-3
head -c 9 "$work/dl/teach.bvh" | grep -q HIERARCHY
"$reference" --bvh "$work/dl/teach.bvh" "$work/state.json" 2e-3
echo "web browser: ok"
