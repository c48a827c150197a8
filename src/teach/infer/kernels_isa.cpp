// The kernels of kernels.h for one instruction set. This file is compiled once per ISA with
// that ISA's flags and TEACH_ISA_NAME defined (see CMakeLists.txt); everything here has internal
// linkage except the one table getter, so no instruction of another ISA can leak into code that
// runs before dispatch. No standard-library templates for the same reason.
#include "teach/infer/kernels.h"
#include "teach/infer/simd.h"

#ifndef TEACH_ISA_NAME
#error "compile kernels_isa.cpp with -DTEACH_ISA_NAME=<isa>"
#endif

namespace teach::infer {
namespace {

// Register tile: MR rows x NV vectors. kPanel is a whole number of passes of NV vectors.
#if TEACH_SIMD_AVX512
constexpr int MR = 12, NV = 2;
#elif TEACH_SIMD_AVX2
constexpr int MR = 6, NV = 2;
#elif TEACH_SIMD_WASM
constexpr int MR = 4, NV = 4;
#else
constexpr int MR = 4, NV = 8;
#endif
constexpr int L = V::L;
constexpr int PASS = NV * L;
static_assert(kPanel % PASS == 0, "a panel is a whole number of passes");

inline int64_t lmin(int64_t a, int64_t b) { return a < b ? a : b; }

inline V activate_v(V x, Activation act) {
  if (act == Activation::gelu) return V::set(0.5f) * x * (V::set(1.0f) + erf(x * V::set(0.70710678118654752f)));
  if (act == Activation::relu) return max(x, V::zero());
  return x;
}

// One MR' x PASS tile of C = A B over the whole K. With kCopyB, each row of B is read through a
// zero-padded copy of its first `ncols` values (the last panel of an unpadded B).
template <int R, bool kCopyB>
void micro(int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb, float* C, int64_t ldc, int ncols,
           const float* bias, const float* res, int64_t ldr, Activation act) {
  V acc[R][NV];
  for (int i = 0; i < R; ++i)
    for (int v = 0; v < NV; ++v) acc[i][v] = V::zero();
  float brow[PASS];
  if (kCopyB)
    for (int c = 0; c < PASS; ++c) brow[c] = 0.0f;
  for (int64_t k = 0; k < K; ++k) {
    const float* bk = B + k * ldb;
    if (kCopyB) {
      for (int c = 0; c < ncols; ++c) brow[c] = bk[c];
      bk = brow;
    }
    V b[NV];
#pragma GCC unroll 8
    for (int v = 0; v < NV; ++v) b[v] = V::load(bk + v * L);
#pragma GCC unroll 12
    for (int i = 0; i < R; ++i) {
      const V a = V::set(A[i * lda + k]);
#pragma GCC unroll 8
      for (int v = 0; v < NV; ++v) acc[i][v] = fma(a, b[v], acc[i][v]);
    }
  }
  if (ncols == PASS) {
    for (int i = 0; i < R; ++i)
      for (int v = 0; v < NV; ++v) {
        V x = acc[i][v];
        if (bias) x = x + V::load(bias + v * L);
        if (res) x = x + V::load(res + i * ldr + v * L);
        activate_v(x, act).store(C + i * ldc + v * L);
      }
    return;
  }
  // A partial tile: the same vector code on zero-padded copies, then the valid columns.
  float bpad[PASS], rpad[PASS], out[PASS];
  for (int c = 0; c < PASS; ++c) bpad[c] = c < ncols && bias ? bias[c] : 0.0f;
  for (int i = 0; i < R; ++i) {
    for (int c = 0; c < PASS; ++c) rpad[c] = c < ncols && res ? res[i * ldr + c] : 0.0f;
    for (int v = 0; v < NV; ++v) {
      V x = acc[i][v];
      if (bias) x = x + V::load(bpad + v * L);
      if (res) x = x + V::load(rpad + v * L);
      activate_v(x, act).store(out + v * L);
    }
    for (int c = 0; c < ncols; ++c) C[i * ldc + c] = out[c];
  }
}

using MicroFn = void (*)(int64_t, const float*, int64_t, const float*, int64_t, float*, int64_t, int, const float*,
                         const float*, int64_t, Activation);

template <bool kCopyB, int... Rs>
struct MicroTable {
  static constexpr MicroFn fns[sizeof...(Rs)] = {&micro<Rs, kCopyB>...};
};
#if TEACH_SIMD_AVX512
using Plain = MicroTable<false, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12>;
using Copied = MicroTable<true, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12>;
#elif TEACH_SIMD_AVX2
using Plain = MicroTable<false, 1, 2, 3, 4, 5, 6>;
using Copied = MicroTable<true, 1, 2, 3, 4, 5, 6>;
#else
using Plain = MicroTable<false, 1, 2, 3, 4>;
using Copied = MicroTable<true, 1, 2, 3, 4>;
#endif

void gemm_tiles(const Gemm& g, int64_t m0, int64_t m1, int64_t p0, int64_t p1) {
  for (int64_t p = p0; p < p1; ++p) {
    const float* panel = g.B.data + p * g.B.panel_stride;
    for (int q = 0; q < kPanel / PASS; ++q) {
      const int64_t col = p * kPanel + q * PASS;
      if (col >= g.N) break;
      const int ncols = int(lmin(PASS, g.N - col));
      const bool copy = !g.B.padded && ncols < PASS;
      for (int64_t m = m0; m < m1; m += MR) {
        const int r = int(lmin(MR, m1 - m));
        const MicroFn fn = copy ? Copied::fns[r - 1] : Plain::fns[r - 1];
        fn(g.K, g.A + m * g.lda, g.lda, panel + q * PASS, g.B.ldb, g.C + m * g.ldc + col, g.ldc, ncols,
           g.bias ? g.bias + col : nullptr, g.residual ? g.residual + m * g.ldr + col : nullptr, g.ldr, g.act);
      }
    }
  }
}

void softmax(float* x, int64_t n) {
  const int64_t nv = n / L * L;
  float tail[L];
  V mv = V::set(-INFINITY);
  for (int64_t i = 0; i < nv; i += L) mv = max(mv, V::load(x + i));
  float m = hmax(mv);
  for (int64_t i = nv; i < n; ++i) m = x[i] > m ? x[i] : m;
  const V mm = V::set(m);
  V sv = V::zero();
  for (int64_t i = 0; i < nv; i += L) {
    const V e = exp(V::load(x + i) - mm);
    e.store(x + i);
    sv = sv + e;
  }
  for (int c = 0; c < L; ++c) tail[c] = nv + c < n ? x[nv + c] : -INFINITY;
  const V e = exp(V::load(tail) - mm);
  e.store(tail);
  sv = sv + e;
  for (int64_t i = nv; i < n; ++i) x[i] = tail[i - nv];
  const V inv = V::set(1.0f / hsum(sv));
  for (int64_t i = 0; i < nv; i += L) (V::load(x + i) * inv).store(x + i);
  for (int64_t i = nv; i < n; ++i) x[i] *= 1.0f / hsum(sv);
}

void layer_norm(float* x, int64_t n, const float* gamma, const float* beta, float eps) {
  const int64_t nv = n / L * L;
  V sv = V::zero();
  for (int64_t i = 0; i < nv; i += L) sv = sv + V::load(x + i);
  float s = hsum(sv);
  for (int64_t i = nv; i < n; ++i) s += x[i];
  const float mean = s / float(n);
  const V mv = V::set(mean);
  V qv = V::zero();
  for (int64_t i = 0; i < nv; i += L) {
    const V d = V::load(x + i) - mv;
    qv = fma(d, d, qv);
  }
  float q = hsum(qv);
  for (int64_t i = nv; i < n; ++i) q += (x[i] - mean) * (x[i] - mean);
  const float rstd = 1.0f / sqrtf(q / float(n) + eps), shift = -mean * rstd;
  const V rs = V::set(rstd), sh = V::set(shift);
  for (int64_t i = 0; i < nv; i += L)
    fma(fma(V::load(x + i), rs, sh), V::load(gamma + i), V::load(beta + i)).store(x + i);
  for (int64_t i = nv; i < n; ++i) x[i] = (x[i] * rstd + shift) * gamma[i] + beta[i];
}

void activate(float* x, int64_t n, Activation act) {
  const int64_t nv = n / L * L;
  for (int64_t i = 0; i < nv; i += L) activate_v(V::load(x + i), act).store(x + i);
  float tail[L];
  for (int c = 0; c < L; ++c) tail[c] = nv + c < n ? x[nv + c] : 0.0f;
  activate_v(V::load(tail), act).store(tail);
  for (int64_t i = nv; i < n; ++i) x[i] = tail[i - nv];
}

#define TEACH_STR2(x) #x
#define TEACH_STR(x) TEACH_STR2(x)
constexpr KernelTable kTable = {TEACH_STR(TEACH_ISA_NAME), &gemm_tiles, &softmax, &layer_norm, &activate};

}  // namespace

#define TEACH_CAT2(a, b) a##b
#define TEACH_CAT(a, b) TEACH_CAT2(a, b)
const KernelTable* TEACH_CAT(kernel_table_, TEACH_ISA_NAME)() { return &kTable; }

}  // namespace teach::infer
