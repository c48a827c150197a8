#include "teach/geometry/slerp.h"

#include <torch/torch.h>

#include "teach/core/error.h"
#include "teach/geometry/rotation.h"

namespace teach::geometry {

at::Tensor slerp(const at::Tensor& q0_in, const at::Tensor& q1_in, const at::Tensor& t_in) {
  if (q0_in.size(-1) != 4 || q1_in.size(-1) != 4) throw Error("slerp: expected (..., 4) quaternions");
  auto q0 = q0_in / q0_in.norm(2, -1, true).clamp_min(1e-12);
  auto q1 = q1_in / q1_in.norm(2, -1, true).clamp_min(1e-12);
  auto dot = (q0 * q1).sum(-1, true);
  // q and -q are the same rotation: take the shorter arc.
  q1 = torch::where(dot < 0, -q1, q1);
  dot = dot.abs();
  auto t = t_in.to(q0.dtype()).unsqueeze(-1);
  auto linear = (1.0 - dot) < 0.01;
  auto omega = torch::acos(torch::where(linear, torch::zeros_like(dot), dot));
  auto sin_omega = torch::where(linear, torch::ones_like(omega), torch::sin(omega));
  auto w0 = torch::where(linear, 1.0 - t, torch::sin((1.0 - t) * omega) / sin_omega);
  auto w1 = torch::where(linear, t, torch::sin(t * omega) / sin_omega);
  auto out = w0 * q0 + w1 * q1;
  return out / out.norm(2, -1, true).clamp_min(1e-12);
}

at::Tensor slerp_weights(int64_t W, at::ScalarType dtype) {
  if (W < 0) throw Error("slerp_weights: W must be >= 0, got " + std::to_string(W));
  return torch::linspace(0.0, 1.0, W + 2, torch::TensorOptions().dtype(dtype)).narrow(0, 1, W);
}

}  // namespace teach::geometry
