#!/usr/bin/env bash
# Sets up whatever is missing, builds, and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cd build
ctest -j2 --output-on-failure --timeout 900
