#!/usr/bin/env bash
# Sets up whatever is missing (Debian packages and pinned npm packages for the torch-free
# `teach`), builds only the teach executable, and runs teach's main job: three instructions
# from the shipped TEACH model's vocabulary become one motion, written to out/ as npz (result
# and AMASS-style), BVH, GLB, a self-contained HTML viewer and an MP4.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --core
./build/teach generate "walk" 3 "punch/strike" 2 "walk" 3 --out-dir out --name teach_demo
echo "open out/teach_demo.html in a browser, play out/teach_demo.mp4, or import out/teach_demo.glb / .bvh in Blender"
