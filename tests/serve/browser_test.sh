#!/usr/bin/env bash
# ctest serve.browser: teach serve's web app in headless Chromium (browser_test.mjs), then the
# downloaded BVH is checked: the same bytes as the API gives for the state the app was left in
# (walk 4 s, dance 2 s, seed 0), and a BVH of 180 frames. Bounded: the server is killed at exit.
# Usage: browser_test.sh TEACH_BIN SOURCE_DIR [SCREENSHOT.png]
set -euo pipefail
teach=$1 src=$2
work=$(mktemp -d)
shot=${3:-$work/app.png}
server=""
trap '[ -n "$server" ] && kill "$server" 2>/dev/null; rm -rf "$work"' EXIT
"$teach" serve --port 0 2>"$work/serve.log" &
server=$!
for _ in $(seq 300); do grep -q "listening on" "$work/serve.log" && break; sleep 0.1; done
port=$(grep -o 'http://127.0.0.1:[0-9]*' "$work/serve.log" | grep -o '[0-9]*$')
[ -n "$port" ] || { echo "the server did not start"; cat "$work/serve.log"; exit 1; }
mkdir -p "$work/dl"
timeout 120 node "$src/tests/serve/browser_test.mjs" "$port" "$shot" "$work/dl" | tee "$work/seen.json"
curl -sf -m 30 -H 'Content-Type: application/json' \
  -d '{"model": "teach", "actions": [{"text": "walk", "seconds": 4}, {"text": "dance", "seconds": 2}], "seed": 0, "align": "full", "format": "bvh"}' \
  "http://127.0.0.1:$port/v1/generate" >"$work/api.bvh"
cmp "$work/dl/teach.bvh" "$work/api.bvh" || { echo "the download differs from the API's BVH"; exit 1; }
head -c 9 "$work/dl/teach.bvh" | grep -q HIERARCHY
grep -q "^Frames: 180$" "$work/dl/teach.bvh" || { echo "the BVH does not hold 180 frames"; exit 1; }
echo "the downloaded BVH equals the API's for the same state and has 180 frames"
echo "serve browser: ok"
