#!/usr/bin/env bash
# Sets up whatever is missing, builds, and runs teach's main job: three instructions from the
# shipped TEACH model's vocabulary become one motion, written to out/ as npz (result and
# AMASS-style), BVH, GLB, a self-contained HTML viewer and an MP4.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
./build/teach generate "walk" 3 "punch/strike" 2 "walk" 3 --out-dir out --name teach_demo
