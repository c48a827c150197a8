#!/usr/bin/env bash
# ctest layers.refuse_wrong_way: a layer compiles against its own include tree only, so a source
# of a low layer that includes a higher one fails to compile, and one that includes a lower one
# compiles. Usage: wrong_way.sh CXX BUILD_DIR
set -euo pipefail
cxx=$1 build=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
inc=$(pkg-config --cflags-only-I nlohmann_json 2>/dev/null || true)
# body (level 3) may include geometry (below it) ...
printf '#include "teach/geometry/rotation.h"\nint main() { return 0; }\n' > "$tmp/ok.cpp"
"$cxx" -std=c++20 -fsyntax-only $inc -I "$build/layers/body" "$tmp/ok.cpp"
# ... but not io (above it): the header is not on its path at all.
printf '#include "teach/io/result_npz.h"\nint main() { return 0; }\n' > "$tmp/bad.cpp"
if "$cxx" -std=c++20 -fsyntax-only $inc -I "$build/layers/body" "$tmp/bad.cpp" 2> "$tmp/err"; then
  echo "layers: body compiled an include of io" >&2
  exit 1
fi
grep -q "teach/io/result_npz.h: No such file" "$tmp/err"
echo "layers: body compiles geometry's header and refuses io's"
