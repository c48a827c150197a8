#!/usr/bin/env bash
# Sets up whatever is missing, builds, and runs teach's main job.
# Until generation lands, the newest working pipeline step: retarget the shared motion-capture
# corpus onto the SMPL body and write the prepared dataset (out/mocap_dataset.npz), with the
# per-clip, per-rig and total retargeting errors.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
./build/teach --version
mkdir -p out
./build/teach prepare --bvh-labels ../shared/data/mocap/labels.tsv --out out/mocap_dataset.npz
