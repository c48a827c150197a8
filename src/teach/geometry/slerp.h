// Quaternion slerp with the rules of TEACH's transition smoothing (SPEC §6.2).
#pragma once

#include <ATen/core/Tensor.h>

namespace teach::geometry {

// Interpolates between q0 and q1 (..., 4) at t (a tensor broadcastable to (...)).
// Both are normalized; if their dot is negative q1 is negated (shorter arc); where
// 1 - dot < 0.01 the normalized lerp is used instead of the sine formula.
at::Tensor slerp(const at::Tensor& q0, const at::Tensor& q1, const at::Tensor& t);

// The W interior weights of linspace(0, 1, W + 2): the frames strictly between the two ends.
at::Tensor slerp_weights(int64_t W, at::ScalarType dtype);

}  // namespace teach::geometry
