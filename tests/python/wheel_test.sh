#!/usr/bin/env bash
# ctest python.wheel: scripts/build_wheel.sh's wheel, unpacked into an empty folder and used from
# another one with an empty HOME (no setup cache) and no TEACH_* variables: it must bring its
# models, text encoder, plugins and three.js along. Usage: wheel_test.sh BUILD_DIR
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "$1" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
whl=$(bash "$root/scripts/build_wheel.sh" "$build" "$tmp/dist" | tail -1)
echo "wheel: $(basename "$whl") $(du -m "$whl" | cut -f1) MB"
mkdir -p "$tmp/site" "$tmp/home" "$tmp/work"
/usr/bin/python3 -m zipfile -e "$whl" "$tmp/site"
cd "$tmp/work"
env -u TEACH_DATA_DIR -u TEACH_CACHE HOME="$tmp/home" PYTHONPATH="$tmp/site" \
  /usr/bin/python3 - "$tmp/site" <<'PY'
import os, sys
import numpy as np
import teach
site = sys.argv[1]
assert teach.__file__.startswith(site), teach.__file__
m = teach.load()
assert m.path.startswith(site), m.path
x = m.generate([("walk", 2), ("wave hello", 2)])
for ext in ("npz", "glb", "html", "bvh", "mp4"):
    x.save("a." + ext)
assert np.array_equal(np.load("a.npz")["joints"], x.joints)
assert teach.encode_text(["walk"]).shape == (1, 512)
assert teach.load(teach.shipped_model_path("joint")).method == "joint"
maps = open("/proc/self/maps").read()
plugins = sorted({l.split()[-1] for l in maps.splitlines() if "libteach_" in l})
assert plugins and all(p.startswith(site) for p in plugins), plugins
print("wheel: ok from", os.getcwd(), "- outputs", sorted(os.listdir(".")), "- plugins", [os.path.basename(p) for p in plugins])
PY
