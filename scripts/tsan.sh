#!/usr/bin/env bash
# ThreadSanitizer over the tests that share one loaded model (or one server) across threads:
# Generator and USE-Lite concurrent calls, sessions of one generator on several threads, the serve
# Service's worker pool, and teach serve under load (serve.api) and with live sessions (serve.sessions). The torch-free library, those test programs, the CLI and the plugins are built
# with -fsanitize=thread in build-tsan/ (GCC). libgomp is not instrumented and its parallel regions
# give TSan false reports, so everything runs with one OpenMP thread (OMP_NUM_THREADS=1, and
# OMP_THREAD_LIMIT=1 for the calls that ask for a team of their own): the
# threads under test are the callers' own, which is the sharing the tests are about.
# Usage: scripts/tsan.sh      (used by .ci/run after scripts/sanitize.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
SAN="-fsanitize=thread -fno-omit-frame-pointer"
if [ ! -f build-tsan/CMakeCache.txt ]; then
  flock /tmp/teach-build.lock cmake -S . -B build-tsan -DTEACH_TORCH=OFF -DTEACH_PYTHON=OFF -DTEACH_WASM=OFF \
    -DTEACH_WERROR=${TEACH_WERROR:-OFF} -DTEACH_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DTEACH_OPT_FLAGS="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_CXX_FLAGS="$SAN -Wno-maybe-uninitialized -Wno-tsan" \
    -DCMAKE_C_FLAGS="$SAN" -DTEACH_TEST_COMPILE_OPTIONS=-O0 -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" >/dev/null
fi
flock /tmp/teach-build.lock cmake --build build-tsan -j2 --target teach_tests_generate teach_tests_text teach_tests_serve teach_cli
cd build-tsan
export OMP_NUM_THREADS=1 OMP_THREAD_LIMIT=1 TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1
ctest -j2 --output-on-failure --timeout 900 -R '^(Generator\.ConcurrentCallsAgree|UseLiteTest\.ConcurrentCallsAgree|Session\.OneGeneratorServesSessionsOnSeveralThreads|ServeService\.|serve\.api|serve\.sessions)'
echo "tsan: concurrent generation, text encoding and serving clean under ThreadSanitizer (one OpenMP thread)"
