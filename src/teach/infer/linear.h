// A linear layer y = x W^T + b for the inference path: W is the GEMM's B operand, either packed
// once at load (PyTorch's [out, in] layout) or used in place ([in, out], TensorFlow's kernels).
#pragma once

#include <cstddef>
#include <cstdint>

#include "teach/infer/kernels.h"

namespace teach::infer {

struct Linear {
  int64_t in = 0, out = 0;
  MatB w;
  const float* bias = nullptr;  // out values, or null

  // y[rows, out] (row stride ldy) = x[rows, in] (row stride ldx) W^T + b (+ residual[rows,
  // out]) then act. `residual` may be y itself (each element is read before it is written).
  void operator()(const float* x, int64_t rows, int64_t ldx, float* y, int64_t ldy, int threads,
                  Activation act = Activation::none, const float* residual = nullptr, int64_t ldr = 0) const;
  // The same inside an OpenMP team (kernels.h gemm_shared): every thread of the team calls it.
  void shared(const float* x, int64_t rows, int64_t ldx, float* y, int64_t ldy, Activation act = Activation::none,
              const float* residual = nullptr, int64_t ldr = 0) const;
};

// Floats that pack_linear writes for an [out, in] weight.
size_t packed_floats(int64_t out, int64_t in);
// Packs W [out, in] (row-major) into dst (packed_floats(out, in) floats, zero-padded panels).
// `bias` (out values or null) and dst must outlive the layer.
Linear pack_linear(const float* W, const float* bias, int64_t out, int64_t in, float* dst);
// W [in, out] row-major, used in place.
Linear view_linear(const float* W, const float* bias, int64_t in, int64_t out);

}  // namespace teach::infer
