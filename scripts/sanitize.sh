#!/usr/bin/env bash
# The torch-free library (the whole inference path, data, exports, evaluation), its tests and
# the teach CLI, built with AddressSanitizer + UndefinedBehaviorSanitizer in build-asan/ and run
# with ctest: any sanitizer report fails the run (-fno-sanitize-recover=all, halt_on_error).
# teach-train is left out: LibTorch is not instrumented; so are the WebAssembly build (emscripten
# compiles it; the plain build tests it) and the Python module (python3 would
# need the ASan runtime preloaded), whose C++ side is the same public API the CLI tests cover.
# The real-client tests (Blender, Chromium, the Khronos validator) run outside programs the
# sanitizers do not see; the plain build's test suite runs them.
# Usage: scripts/sanitize.sh      (used by .ci/run after scripts/test.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
SAN="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
# GCC's manual: sanitizers raise the rate of false -Wmaybe-uninitialized warnings (here: inside
# libstdc++'s <regex> at -O1), so that one warning is off in this build; -Werror stays on.
WARN="-Wno-maybe-uninitialized"
# Compile time (CI's budget): the library at -O1 (the plain build's -O2 under ASan: 36 s for
# serve/service.cpp, -O1 24 s), the test programs (assertions, little compute) at -O0 (test_npy.cpp:
# 33 s at -O2, 11 s at -O0), line tables only (-g1: all the reports' stack traces use).
if [ ! -f build-asan/CMakeCache.txt ]; then
  flock /tmp/teach-build.lock cmake -S . -B build-asan -DTEACH_TORCH=OFF -DTEACH_PYTHON=OFF -DTEACH_WASM=OFF -DTEACH_WERROR=${TEACH_WERROR:-OFF} -DTEACH_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DTEACH_OPT_FLAGS="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_CXX_FLAGS="$SAN $WARN" -DCMAKE_C_FLAGS="$SAN $WARN" \
    -DTEACH_TEST_COMPILE_OPTIONS=-O0 -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
fi
flock /tmp/teach-build.lock cmake --build build-asan -j2
cd build-asan
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/../tests/sanitizer/lsan.supp:print_suppressions=0
ctest -j2 --output-on-failure --timeout 900 -E '^(ExportClients|HtmlViewerChromium)\.'
echo "sanitize: the torch-free library, its tests and the CLI clean under ASan + UBSan"
