#!/usr/bin/env bash
# Sets up whatever is missing (Debian packages and pinned npm packages for the torch-free
# `teach`), builds only the teach executable, and runs teach's main job: three instructions
# from the shipped TEACH model's vocabulary become one motion, written to out/ as npz (result
# and AMASS-style), BVH, GLB, a self-contained HTML viewer and an MP4.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "run: setting up what is missing (Debian packages, npm packages, a build of teach); a first run takes a few minutes"
bash scripts/setup.sh --core
echo "run [${SECONDS}s]: generating \"walk\" 3 s, \"punch/strike\" 2 s, \"walk\" 3 s with the shipped TEACH model"
./build/teach generate "walk" 3 "turn around" 2 "jump" 1.5 "stand still" 1.5 --out-dir out --name teach_demo
echo "run [${SECONDS}s]: done. Open out/teach_demo.html in a browser (a 3D viewer with the prompts on a timeline),"
echo "  play out/teach_demo.mp4, import out/teach_demo.glb or .bvh in Blender, or load out/teach_demo.npz in numpy;"
echo "  python3 -c 'import teach' works too (README: Python and Blender)"
