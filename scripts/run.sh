#!/usr/bin/env bash
# Sets up whatever is missing, builds, and runs teach's main job.
# (Until generation lands, the newest working step: the runtime report and a check of the
# released BABEL feature statistics.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
./build/teach --version
./build/teach stats ../shared/data/stats/teach_babel-amass_rfeats_mean_std.tsv
