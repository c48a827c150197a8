#!/usr/bin/env bash
# Builds a wheel of the Python module offline, from Debian packages only (python3-wheel packs it):
#   dist/teach-<version>-cp311-cp311-linux_x86_64.whl
# The package holds the native module and its plugins (libteach_*.so) and, in teach/share/teach
# (the data folder the library finds next to itself, docs/INSTALL.md), the three shipped models,
# the Universal Sentence Encoder Lite weights, three.js (for .html exports), the rig maps and the
# label tables, so that it runs without the checkout or the setup cache. It is a wheel for Debian 12
# (x86-64, Python 3.11) with the runtime libraries the module links: libicu72, libgomp1, and for
# the plugins libzip4, libcairo2, libtinygltf (not a manylinux wheel).
# Install: pip install dist/teach-*.whl, or unzip it into a folder on sys.path.
# Usage: scripts/build_wheel.sh [BUILD_DIR] [OUT_DIR]   (defaults: build, dist)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build} out=${2:-dist}
py=/usr/bin/python3
"$py" -c 'import wheel' 2>/dev/null || { echo "build_wheel: needs Debian's python3-wheel (apt-get install python3-wheel)" >&2; exit 1; }
flock /tmp/teach-build.lock cmake --build "$build" -j2 --target teach_python
version=$("$py" -c 'import re,sys; print(re.search(r"project\(teach VERSION ([0-9.]+)", open("CMakeLists.txt").read())[1])')
data=$build/share/teach  # the build tree's data folder (links into the checkout and setup's npm cache)
use=$data/use_lite three=$data/three
for f in "$use/dist/model.json" "$three/build/three.module.min.js"; do
  [ -f "$f" ] || { echo "build_wheel: $f is missing (run scripts/setup.sh)" >&2; exit 1; }
done

stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
pkg=$stage/teach
share=$pkg/share/teach
mkdir -p "$share/three/build" "$share/use_lite/dist"
cp "$build"/python/teach/{__init__.py,_teach.pyi,py.typed} "$build"/python/teach/_teach.*.so "$pkg/"
cp "$build"/libteach_*.so "$pkg/"  # found beside _teach.so (teach/core/data_dir.h)
for m in teach independent joint; do
  mkdir -p "$share/models/$m"
  cp models/$m/model.safetensors "$share/models/$m/"
  [ -f models/$m/vocabulary.tsv ] && cp models/$m/vocabulary.tsv "$share/models/$m/"
done
cp -r data/rigs data/labels "$share/"
cp "$use"/dist/model.json "$use"/dist/group1-shard* "$use"/dist/vocab.json "$share/use_lite/dist/"
cp "$use"/package.json "$share/use_lite/"
cp "$three/build/three.module.min.js" "$share/three/build/"
cp "$three"/package.json "$share/three/"
[ -f "$three/LICENSE" ] && cp "$three/LICENSE" "$share/three/"
[ -f "$use/LICENSE" ] && cp "$use/LICENSE" "$share/use_lite/"
info=$stage/teach-$version.dist-info
mkdir -p "$info"
cat > "$info/METADATA" <<EOF
Metadata-Version: 2.1
Name: teach
Version: $version
Summary: TEACH text-to-motion generation (Athanasiou et al., 3DV 2022) on a torch-free C++ core
Requires-Python: >=3.11,<3.12
Requires-Dist: numpy
License: see the teach repository; bundled: Universal Sentence Encoder Lite (Apache-2.0), three.js (MIT)
EOF
cat > "$info/WHEEL" <<EOF
Wheel-Version: 1.0
Generator: teach scripts/build_wheel.sh
Root-Is-Purelib: false
Tag: cp311-cp311-linux_x86_64
EOF
mkdir -p "$out"
"$py" -m wheel pack "$stage" -d "$out" >/dev/null  # writes RECORD (hashes) and the .whl
ls "$out"/teach-"$version"-cp311-cp311-linux_x86_64.whl
