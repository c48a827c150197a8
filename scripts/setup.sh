#!/usr/bin/env bash
# Installs whatever the project needs that is missing (Debian packages, pinned npm packages),
# then configures and builds teach in build/ with -j2. A fast no-op when everything is present
# and built.
#   scripts/setup.sh           everything: teach, teach-train (LibTorch), tests, benchmarks
#   scripts/setup.sh --core    only what `teach` needs (no LibTorch): the main job's setup
#   --no-build                 packages only
set -euo pipefail
cd "$(dirname "$0")/.."
core=0 build=1
for a in "$@"; do
  case "$a" in
    --core) core=1 ;;
    --no-build) build=0 ;;
    *) echo "setup: unknown option $a" >&2; exit 2 ;;
  esac
done

CORE_PACKAGES=(
  g++ cmake make pkg-config git
  nlohmann-json3-dev libcli11-dev libzip-dev libtinygltf-dev libcairo2-dev
  libcpp-httplib-dev                      # teach serve
  libicu-dev                              # NFKC normalization for the text tokenizer
  ffmpeg                                  # MP4/GIF export
  python3 python3-dev python3-numpy pybind11-dev  # the Python module (Debian's system python3, Blender's)
)
FULL_PACKAGES=(
  libtorch-dev libopenblas0-openmp        # teach-train: LibTorch; OpenBLAS (without it torch is ~20x slower)
  libgloo-dev                             # teach-train: the headers c10d's ProcessGroupGloo includes (data-parallel ranks)
  libgtest-dev libgmock-dev clang-format clang-tidy-14 libomp-14-dev  # tests; style; scripts/tidy.sh (clang needs its own omp.h)
  python3-torch python3-pytest python3-wheel  # test references, the PyTorch comparison, the module's tests, its wheel
  chromium                                # headless real-client test of the HTML viewer and the web site
  emscripten                              # teach.wasm for teach web-export (the teach_wasm target)
  blender                                 # headless real-client test of the BVH and GLB exports
  libdnnl-dev libeigen3-dev libblis-dev hyperfine  # benchmarks: the GEMM backends compared, whole-process timing
)
wanted=("${CORE_PACKAGES[@]}")
[ $core = 1 ] || wanted+=("${FULL_PACKAGES[@]}")

missing=()
for p in "${wanted[@]}"; do
  if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" != "install ok installed" ]; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup [${SECONDS}s]: installing ${#missing[@]} Debian packages and what they need: ${missing[*]}"
  bash scripts/apt_install.sh setup "${missing[@]}"
  echo "setup [${SECONDS}s]: Debian packages installed"
else
  echo "setup [${SECONDS}s]: all ${#wanted[@]} Debian packages present"
fi

# npm packages (pinned by version and integrity) go to a cache outside the source tree.
bash scripts/setup_npm.sh

[ $build = 1 ] || exit 0

if [ $core = 1 ]; then
  opts=(-DTEACH_TORCH=OFF -DTEACH_BUILD_TESTS=OFF -DTEACH_BUILD_BENCH=OFF)
  targets=(--target teach_cli teach_python)
else
  opts=(-DTEACH_TORCH=ON -DTEACH_BUILD_TESTS=ON -DTEACH_BUILD_BENCH=ON)
  targets=()
fi
# Configure when there is no build yet or when it was configured for the other mode.
cache=build/CMakeCache.txt
want_torch=$([ $core = 1 ] && echo OFF || echo ON)
werror=${TEACH_WERROR:-OFF}  # .ci/run sets ON: a warning fails CI
if [ ! -f $cache ] || { [ $core = 0 ] && ! grep -q "^TEACH_TORCH:BOOL=ON" $cache; } ||
   { [ $core = 0 ] && ! grep -q "^TEACH_BUILD_TESTS:BOOL=ON" $cache; } ||
   ! grep -q "^TEACH_WERROR:BOOL=$werror" $cache; then
  echo "setup [${SECONDS}s]: configuring build/ (LibTorch $want_torch)"
  cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTEACH_WERROR=$werror "${opts[@]}" >/dev/null
fi
# One build at a time on this 2-core machine: every build goes through the same lock.
echo "setup [${SECONDS}s]: building ${targets[*]:-everything} in build/ (2 jobs; the percentage is cmake's)"
flock /tmp/teach-build.lock cmake --build build -j2 "${targets[@]}"
echo "setup [${SECONDS}s]: build done"

# `import teach` for Debian's python3 and Blender (same interpreter): a .pth file in the system
# site folder names build/python (rewritten only when it names another checkout).
site=$(/usr/bin/python3 -c 'import site; print(site.getsitepackages()[0])')
pth=$site/teach.pth
if [ "$(cat "$pth" 2>/dev/null)" != "$PWD/build/python" ]; then
  mkdir -p "$site" && echo "$PWD/build/python" > "$pth"
  echo "setup: python3 -c 'import teach' now loads build/python ($pth)"
fi
