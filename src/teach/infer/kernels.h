// The numeric kernels of the inference path (GEMM with fused epilogues, softmax, layer norm,
// GELU) behind one table per instruction set, chosen once at run time: AVX-512, AVX2 + FMA or
// plain C++ on x86-64, SIMD128 in WebAssembly. kernels_isa.cpp holds the code once; the build
// compiles it per ISA. TEACH_ISA=avx512|avx2|generic picks a table by hand (tests run each).
//
// GEMM: C[M, N] = A[M, K] B[K, N] (+ bias) (+ residual), then an activation. B's columns come
// in panels of kPanel; each output element is summed over K in order by one thread, so the
// result does not depend on the thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace teach::infer {

inline constexpr int64_t kPanel = 32;

enum class Activation : int { none, gelu, relu };

// B operand: element (k, n) at data[(n / kPanel) * panel_stride + k * ldb + n % kPanel].
// Packed weights (PackedWeights): ldb = kPanel, panel_stride = K * kPanel, zero-padded to whole
// panels. A plain row-major [K, N] matrix: ldb = N, panel_stride = kPanel.
struct MatB {
  const float* data = nullptr;
  int64_t ldb = 0;
  int64_t panel_stride = 0;
  bool padded = false;  // whole panels readable (packed); else the last partial panel is copied
};

struct Gemm {
  int64_t M = 0, N = 0, K = 0;
  const float* A = nullptr;
  int64_t lda = 0;
  MatB B;
  float* C = nullptr;
  int64_t ldc = 0;
  const float* bias = nullptr;      // N values, or null
  const float* residual = nullptr;  // [M, N] added before the activation, or null
  int64_t ldr = 0;
  Activation act = Activation::none;
};

struct KernelTable {
  const char* name;
  // C rows [m0, m1) x panels [p0, p1) of g; every panel fully readable.
  void (*gemm_tiles)(const Gemm& g, int64_t m0, int64_t m1, int64_t p0, int64_t p1);
  void (*softmax)(float* x, int64_t n);  // in place
  // In place: (x - mean) / sqrt(var + eps) * gamma + beta (biased variance, as torch).
  void (*layer_norm)(float* x, int64_t n, const float* gamma, const float* beta, float eps);
  void (*activate)(float* x, int64_t n, Activation act);
};

// The table in use (the best the CPU runs, or $TEACH_ISA).
const KernelTable& kernels();
// Every table this build has that the CPU runs, best first.
std::vector<const KernelTable*> available_kernels();
// Makes `name` the table in use (tests); throws teach::Error if it is not available.
void use_kernels(const std::string& name);

// C = A B (+ bias) (+ residual), activation; on up to `threads` threads (OpenMP).
void gemm(const Gemm& g, int threads = 1);
// The same with the tiles shared by the threads of the enclosing OpenMP team: every thread of
// the team calls it, and it ends with a barrier. Outside a team the caller does every tile.
void gemm_shared(const Gemm& g);
// Runs fn on a team of `threads` threads (each runs fn; shared work inside goes through
// gemm_shared and the other *_shared functions), or on the caller alone when threads <= 1.
void run_team(int threads, const std::function<void()>& fn);

}  // namespace teach::infer
