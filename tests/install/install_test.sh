#!/usr/bin/env bash
# ctest install.relocate: `cmake --install` into a temporary prefix, the prefix moved, then used
# as a user would: the installed teach CLI generates (finding its data next to itself), the C
# example (examples/c) builds against libteach.so with pkg-config and runs, and a C++ consumer
# builds with find_package(teach) and runs, with an empty HOME and no TEACH_* variables.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/first" > "$tmp/install.log"
mv "$tmp/first" "$tmp/moved"
p=$tmp/moved
mkdir -p "$tmp/home" "$tmp/out"
clean=(env -u TEACH_DATA_DIR -u TEACH_CACHE HOME="$tmp/home")
# A library built with sanitizers (scripts/sanitize.sh) needs its consumers built with them too.
cache() { sed -n "s/^$1:[A-Z]*=//p" "$build/CMakeCache.txt"; }
cflags=$(cache CMAKE_C_FLAGS) cxxflags=$(cache CMAKE_CXX_FLAGS) ldflags=$(cache CMAKE_EXE_LINKER_FLAGS)
# The layout.
for f in include/teach/teach.h include/teach/teach.hpp lib/libteach.so lib/libteach.a lib/pkgconfig/teach.pc \
         lib/cmake/teach/teachConfig.cmake lib/teach/libteach_zip.so bin/teach share/teach/models/teach/model.safetensors \
         share/teach/use_lite/dist/model.json share/teach/use_lite/package.json share/teach/three/build/three.module.min.js \
         share/teach/rigs/cmu_asf.json share/teach/labels/paraphrases.tsv; do
  [ -e "$p/$f" ] || { echo "install: no $f" >&2; exit 1; }
done
# The public headers include only standard headers and teach.h.
if grep -h '#include' "$p/include/teach/"* | grep -v '#include <' | grep -v '#include "teach/teach.h"'; then
  echo "install: a public header includes more than standard headers and teach.h" >&2
  exit 1
fi
# The installed CLI.
"${clean[@]}" "$p/bin/teach" generate walk 2 "wave hello" 2 --formats npz,glb,html --out-dir "$tmp/out" --name cli --quiet
[ -s "$tmp/out/cli.npz" ] && [ -s "$tmp/out/cli.glb" ] && [ -s "$tmp/out/cli.html" ]
# C with pkg-config (the model from the data folder: NULL path).
cc -std=c11 $cflags $ldflags "$src/examples/c/generate.c" $(PKG_CONFIG_PATH="$p/lib/pkgconfig" pkg-config --cflags --libs teach) \
  -lm -o "$tmp/c_example"
"${clean[@]}" "$tmp/c_example" "$p/share/teach/models/teach/model.safetensors" "$tmp/out" > "$tmp/c.log"
grep -q "^teach " "$tmp/c.log"
# C++ with find_package: the three lines of README's consumer.
mkdir -p "$tmp/consumer"
cat > "$tmp/consumer/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.20)
project(consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(teach REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE teach::teach)
CMAKE
cat > "$tmp/consumer/main.cpp" <<'CPP'
#include <cstdio>
#include <teach/teach.hpp>
int main(int argc, char** argv) {
  const auto model = teach::Model::load();
  const auto motion = model.generate({{"walk", 60}, {"jump", 45}});
  teach::save(motion, std::string(argv[1]) + "/cpp.glb");
  std::printf("teach %s: %lld frames, %s\n", teach::version(), (long long)motion.frames,
              teach::name_of(model.method()).c_str());
  try {
    model.generate({{"", 30}});
  } catch (const teach::Error& e) {
    std::printf("error: %s\n", e.what());
  }
  return argc > 1 ? 0 : 1;
}
CPP
cmake -S "$tmp/consumer" -B "$tmp/consumer/build" -DCMAKE_PREFIX_PATH="$p" -DCMAKE_CXX_FLAGS="$cxxflags" \
  -DCMAKE_EXE_LINKER_FLAGS="$ldflags" > "$tmp/cmake.log"
cmake --build "$tmp/consumer/build" > "$tmp/build.log"
"${clean[@]}" "$tmp/consumer/build/consumer" "$tmp/out" | tee "$tmp/cpp.log"
grep -q "105 frames, teach" "$tmp/cpp.log" && grep -q "^error: " "$tmp/cpp.log" && [ -s "$tmp/out/cpp.glb" ]
# libteach.so exports the public API only (besides the standard library's template instances).
syms=$(nm -D --defined-only "$p/lib/libteach.so" | c++filt | awk '$2 ~ /^[TW]$/ { $1 = $2 = ""; print substr($0, 3) }')
public=$(grep -cE '^(teach::|teach_)' <<< "$syms" || true)
internal=$(grep -E '^teach::[a-z_]+::' <<< "$syms" | grep -vE '^teach::(Model|SentenceEncoder|Error)::' || true)
echo "install: libteach.so exports $public teach functions, $(grep -c . <<< "$internal" || true) of them internal"
[ -n "$internal" ] && echo "$internal" | head -5
[ -z "$internal" ]
echo "install: moved prefix works (CLI, C with pkg-config, C++ with find_package)"
