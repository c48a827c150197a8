#include "teach/infer/linear.h"

#include <algorithm>

namespace teach::infer {

void Linear::operator()(const float* x, int64_t rows, int64_t ldx, float* y, int64_t ldy, int threads, Activation act,
                        const float* residual, int64_t ldr) const {
  Gemm g;
  g.M = rows, g.N = out, g.K = in;
  g.A = x, g.lda = ldx;
  g.B = w;
  g.C = y, g.ldc = ldy;
  g.bias = bias;
  g.residual = residual, g.ldr = ldr;
  g.act = act;
  gemm(g, threads);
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
