#!/usr/bin/env bash
# Installs whatever the project needs that is missing (Debian packages), then configures and
# builds teach in build/ with -j2. A fast no-op when everything is present and built.
# Usage: scripts/setup.sh [--no-build]
set -euo pipefail
cd "$(dirname "$0")/.."

DEBIAN_PACKAGES=(
  g++ cmake make pkg-config git
  libtorch-dev libopenblas0-openmp        # LibTorch; OpenBLAS (without it torch is ~20x slower)
  nlohmann-json3-dev libcli11-dev libzip-dev libtinygltf-dev libcairo2-dev
  libicu-dev                              # NFKC normalization for the text tokenizer
  libgtest-dev libgmock-dev libbenchmark-dev
  ffmpeg python3 python3-numpy python3-torch  # video export; Debian's python for test references
  chromium                                # headless real-client test of the HTML viewer
  blender                                 # headless real-client test of the BVH and GLB exports
)

missing=()
for p in "${DEBIAN_PACKAGES[@]}"; do
  if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" != "install ok installed" ]; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# npm packages (pinned by version and integrity) go to a cache outside the source tree.
if [ -f scripts/setup_npm.sh ]; then bash scripts/setup_npm.sh; fi

[ "${1:-}" = "--no-build" ] && exit 0

if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
# One build at a time on this 2-core machine: every build goes through the same lock.
flock /tmp/teach-build.lock cmake --build build -j2
