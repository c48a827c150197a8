#!/usr/bin/env bash
# ctest web.node: `teach web-export` twice (the default compact weights and f32), the native
# reference (web_reference) once, then node_equality.mjs on each site: joints within 1e-3 m of
# native with compact weights and within 1e-5 m with f32 weights, tokens equal on the 41 sentences.
# Usage: node_test.sh TEACH_BIN WEB_REFERENCE_BIN SOURCE_DIR
set -euo pipefail
teach=$1 reference=$2 src=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$teach" web-export "$work/compact" | tail -1
"$teach" web-export "$work/f32" --precision f32 | tail -1
"$reference" "$src/tests/web/sequences.json" "$src/tests/ref/use_sentences.json" >"$work/native.json"
node "$src/tests/web/node_equality.mjs" "$work/compact" "$work/native.json" 1e-3 "$src"
node "$src/tests/web/node_equality.mjs" "$work/f32" "$work/native.json" 1e-5 "$src"
echo "web node: both precisions ok"
