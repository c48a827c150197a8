#include "teach/infer/linear.h"

#include <algorithm>

namespace teach::infer {

namespace {

Gemm make_gemm(const Linear& l, const float* x, int64_t rows, int64_t ldx, float* y, int64_t ldy, Activation act,
               const float* residual, int64_t ldr) {
  Gemm g;
  g.M = rows, g.N = l.out, g.K = l.in;
  g.A = x, g.lda = ldx;
  g.B = l.w;
  g.C = y, g.ldc = ldy;
  g.bias = l.bias;
  g.residual = residual, g.ldr = ldr;
  g.act = act;
  return g;
}

}  // namespace

void Linear::operator()(const float* x, int64_t rows, int64_t ldx, float* y, int64_t ldy, int threads, Activation act,
                        const float* residual, int64_t ldr) const {
  gemm(make_gemm(*this, x, rows, ldx, y, ldy, act, residual, ldr), threads);
}

void Linear::shared(const float* x, int64_t rows, int64_t ldx, float* y, int64_t ldy, Activation act,
                    const float* residual, int64_t ldr) const {
  gemm_shared(make_gemm(*this, x, rows, ldx, y, ldy, act, residual, ldr));
}

size_t packed_floats(int64_t out, int64_t in) { return size_t((out + kPanel - 1) / kPanel) * size_t(in) * kPanel; }

Linear pack_linear(const float* W, const float* bias, int64_t out, int64_t in, float* dst) {
  const int64_t panels = (out + kPanel - 1) / kPanel;
  for (int64_t p = 0; p < panels; ++p) {
    float* panel = dst + p * in * kPanel;
    const int64_t cols = std::min(kPanel, out - p * kPanel);
    for (int64_t k = 0; k < in; ++k) {
      float* row = panel + k * kPanel;
      for (int64_t j = 0; j < cols; ++j) row[j] = W[(p * kPanel + j) * in + k];
      for (int64_t j = cols; j < kPanel; ++j) row[j] = 0.0f;
    }
  }
  return {in, out, MatB{dst, kPanel, in * kPanel, true}, bias};
}

Linear view_linear(const float* W, const float* bias, int64_t in, int64_t out) {
  return {in, out, MatB{W, out, kPanel, out % kPanel == 0}, bias};
}

}  // namespace teach::infer
