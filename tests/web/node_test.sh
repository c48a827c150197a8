#!/usr/bin/env bash
# ctest web.node: `teach web-export` twice (the default compact weights and f32), the native
# reference (web_reference) once, then node_equality.mjs on each site: joints within 1e-3 m of
# native with compact weights and within 1e-4 m with f32 weights (the equality suite's joint
# bound: wasm and native features agree to ~1e-6, and the shipped TEACH's few ill-conditioned
# rot6d frames turn that into up to ~1.5e-5 m), tokens equal on the 41 sentences;
# the first sequence's GLB (glTF validator) and npz (numpy) as the page makes them.
# Usage: node_test.sh TEACH_BIN WEB_REFERENCE_BIN SOURCE_DIR
set -euo pipefail
teach=$1 reference=$2 src=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$teach" web-export "$work/compact" | tail -1
"$teach" web-export "$work/f32" --precision f32 | tail -1
"$reference" "$src/tests/web/sequences.json" "$src/tests/ref/use_sentences.json" >"$work/native.json"
mkdir -p "$work/out"
node "$src/tests/web/node_equality.mjs" "$work/compact" "$work/native.json" 1e-3 "$src" "$work/out"
# The downloads the page makes: the GLB through the Khronos validator, the npz through numpy.
node "$src/tests/ref/validate_gltf.mjs" "$work/out/seq0.glb" | tee "$work/glb.json"
grep -q '"numErrors":0,' "$work/glb.json" || { echo "the page's GLB has validator errors"; exit 1; }
/usr/bin/python3 - "$work/out/seq0.npz" "$work/native.json" <<'PY'
import json, sys
import numpy as np
z = np.load(sys.argv[1])
ref = np.array(json.load(open(sys.argv[2]))["motions"][0]["joints"]).reshape(-1, 22, 3)
assert z["joints"].shape == ref.shape and z["rots"].shape == (ref.shape[0], 22, 3, 3), z["joints"].shape
d = float(np.abs(z["joints"] - ref).max())
assert d <= 1e-3, d
print(f"the page's npz: keys {sorted(z.files)}, {ref.shape[0]} frames, texts {list(z['texts'])}, max |joint - native| {d:.2e} m")
PY
node "$src/tests/web/node_equality.mjs" "$work/f32" "$work/native.json" 1e-4 "$src"
echo "web node: both precisions ok"
