#include "teach/infer/kernels.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>

#include "teach/core/error.h"

namespace teach::infer {

// One getter per ISA object file that the build compiled (CMakeLists.txt defines the macros).
#if TEACH_KERNELS_AVX512
const KernelTable* kernel_table_avx512();
#endif
#if TEACH_KERNELS_AVX2
const KernelTable* kernel_table_avx2();
#endif
#if TEACH_KERNELS_WASM
const KernelTable* kernel_table_wasm();
#endif
const KernelTable* kernel_table_generic();

namespace {

std::vector<const KernelTable*> detect() {
  std::vector<const KernelTable*> out;
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
#if TEACH_KERNELS_AVX512
  if (__builtin_cpu_supports("avx512f")) out.push_back(kernel_table_avx512());
#endif
#if TEACH_KERNELS_AVX2
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) out.push_back(kernel_table_avx2());
#endif
#endif
#if TEACH_KERNELS_WASM
  out.push_back(kernel_table_wasm());
#endif
  out.push_back(kernel_table_generic());
  return out;
}

const KernelTable* find(const std::string& name) {
  std::string known;
  for (const auto* t : available_kernels()) {
    if (name == t->name) return t;
    known += (known.empty() ? "" : ", ") + std::string(t->name);
  }
  throw Error("TEACH_ISA: '" + printable(name) + "' is not available on this machine (available: " + known + ")");
}

std::atomic<const KernelTable*>& current() {
  static std::atomic<const KernelTable*> table{[] {
    const char* env = std::getenv("TEACH_ISA");
    return env && *env ? find(env) : available_kernels().front();
  }()};
  return table;
}

}  // namespace

std::vector<const KernelTable*> available_kernels() {
  static const std::vector<const KernelTable*> tables = detect();
  return tables;
}

const KernelTable& kernels() { return *current().load(std::memory_order_relaxed); }

void use_kernels(const std::string& name) { current().store(find(name)); }

namespace {

// Tiles of 48 rows (a multiple of every ISA's register tile) x one panel, panel-major so that a
// thread's tiles share their B panels.
constexpr int64_t kTileRows = 48;

}  // namespace

void gemm_shared(const Gemm& g) {
  const KernelTable& k = kernels();
  const int64_t panels = (g.N + kPanel - 1) / kPanel, chunks = (g.M + kTileRows - 1) / kTileRows;
  const int64_t tiles = g.M > 0 ? chunks * panels : 0;
#pragma omp for schedule(static)
  for (int64_t t = 0; t < tiles; ++t) {
    const int64_t p = t / chunks, c = t % chunks;
    k.gemm_tiles(g, c * kTileRows, std::min(g.M, (c + 1) * kTileRows), p, p + 1);
  }
}

void run_team(int threads, const std::function<void()>& fn) {
  if (threads <= 1) {
    fn();
    return;
  }
#pragma omp parallel num_threads(threads)
  fn();
}

void gemm(const Gemm& g, int threads) {
  if (g.M <= 0 || g.N <= 0) return;
  // Below ~0.1 MFLOP a fork/join costs more than it saves.
  if (threads <= 1 || g.M * g.N * g.K < (int64_t(1) << 16)) {
    kernels().gemm_tiles(g, 0, g.M, 0, (g.N + kPanel - 1) / kPanel);
    return;
  }
  run_team(threads, [&] { gemm_shared(g); });
}

}  // namespace teach::infer
