#include "teach/geometry/rotation.h"

#include <torch/torch.h>

#include "teach/core/error.h"

namespace teach::geometry {
namespace {

void check_last(const at::Tensor& t, int64_t n, const char* fn) {
  if (t.dim() < 1 || t.size(-1) != n)
    throw Error(std::string(fn) + ": expected a (..., " + std::to_string(n) + ") tensor, got " +
                c10::str(t.sizes()));
}

void check_mat(const at::Tensor& t, const char* fn) {
  if (t.dim() < 2 || t.size(-1) != 3 || t.size(-2) != 3)
    throw Error(std::string(fn) + ": expected a (..., 3, 3) tensor, got " + c10::str(t.sizes()));
}

// Skew-symmetric matrices [v]x of (..., 3) vectors.
at::Tensor skew(const at::Tensor& v) {
  auto x = v.select(-1, 0), y = v.select(-1, 1), z = v.select(-1, 2);
  auto o = torch::zeros_like(x);
  return torch::stack({o, -z, y, z, o, -x, -y, x, o}, -1).unflatten(-1, {3, 3});
}

// sin(angle/2)/angle, with its Taylor series where angle is tiny.
at::Tensor sin_half_over_angle(const at::Tensor& angle) {
  auto small = angle.abs() < 1e-4;
  auto safe = torch::where(small, torch::ones_like(angle), angle);
  return torch::where(small, 0.5 - angle * angle / 48.0, torch::sin(0.5 * safe) / safe);
}

}  // namespace

at::Tensor axis_angle_to_matrix(const at::Tensor& aa) {
  check_last(aa, 3, "axis_angle_to_matrix");
  auto theta2 = (aa * aa).sum(-1, true).unsqueeze(-1);  // (..., 1, 1)
  auto theta = theta2.sqrt();
  auto small = theta < 1e-4;
  auto safe = torch::where(small, torch::ones_like(theta), theta);
  // R = I + a K + b K^2 with K = [aa]x, a = sin t / t, b = (1 - cos t) / t^2.
  auto a = torch::where(small, 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0, torch::sin(safe) / safe);
  auto b = torch::where(small, 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0,
                        (1.0 - torch::cos(safe)) / (safe * safe));
  auto K = skew(aa);
  auto eye = torch::eye(3, aa.options()).expand_as(K);
  return eye + a * K + b * torch::matmul(K, K);
}

at::Tensor quaternion_standardize(const at::Tensor& q) {
  check_last(q, 4, "quaternion_standardize");
  return torch::where(q.narrow(-1, 0, 1) < 0, -q, q);
}

at::Tensor quaternion_normalize(const at::Tensor& q) {
  check_last(q, 4, "quaternion_normalize");
  return quaternion_standardize(q / q.norm(2, -1, true).clamp_min(1e-12));
}

at::Tensor axis_angle_to_quaternion(const at::Tensor& aa) {
  check_last(aa, 3, "axis_angle_to_quaternion");
  auto angle = aa.norm(2, -1, true);
  auto q = torch::cat({torch::cos(0.5 * angle), aa * sin_half_over_angle(angle)}, -1);
  return quaternion_standardize(q);
}

at::Tensor quaternion_to_axis_angle(const at::Tensor& q_in) {
  check_last(q_in, 4, "quaternion_to_axis_angle");
  auto q = quaternion_standardize(q_in);
  auto xyz = q.narrow(-1, 1, 3);
  auto half = torch::atan2(xyz.norm(2, -1, true), q.narrow(-1, 0, 1));
  return xyz / sin_half_over_angle(2.0 * half);
}

at::Tensor quaternion_to_matrix(const at::Tensor& q_in) {
  check_last(q_in, 4, "quaternion_to_matrix");
  auto q = q_in / q_in.norm(2, -1, true).clamp_min(1e-12);
  auto w = q.select(-1, 0), x = q.select(-1, 1), y = q.select(-1, 2), z = q.select(-1, 3);
  return torch::stack({1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                       2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                       2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)},
                      -1)
      .unflatten(-1, {3, 3});
}

at::Tensor matrix_to_quaternion(const at::Tensor& R) {
  check_mat(R, "matrix_to_quaternion");
  auto m = [&](int i, int j) { return R.select(-2, i).select(-1, j); };
  auto m00 = m(0, 0), m11 = m(1, 1), m22 = m(2, 2);
  // 4 * (w^2, x^2, y^2, z^2); each row below is 4 * q_k * q, so dividing by 2 * sqrt(4 q_k^2)
  // gives q. The largest q_k is the best-conditioned divisor.
  auto q_abs = torch::stack({1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22,
                             1 - m00 - m11 + m22},
                            -1)
                   .clamp_min(0)
                   .sqrt();
  auto a = m(2, 1) - m(1, 2), b = m(0, 2) - m(2, 0), c = m(1, 0) - m(0, 1);
  auto d = m(1, 0) + m(0, 1), e = m(0, 2) + m(2, 0), f = m(2, 1) + m(1, 2);
  auto sq = q_abs * q_abs;
  auto cands = torch::stack({torch::stack({sq.select(-1, 0), a, b, c}, -1),
                             torch::stack({a, sq.select(-1, 1), d, e}, -1),
                             torch::stack({b, d, sq.select(-1, 2), f}, -1),
                             torch::stack({c, e, f, sq.select(-1, 3)}, -1)},
                            -2);
  cands = cands / (2.0 * q_abs.clamp_min(0.1)).unsqueeze(-1);
  auto leading = cands.sizes().vec();
  leading[leading.size() - 2] = 1;
  auto idx = q_abs.argmax(-1, true).unsqueeze(-1).expand(leading);
  return quaternion_normalize(cands.gather(-2, idx).squeeze(-2));
}

at::Tensor matrix_to_axis_angle(const at::Tensor& R) {
  return quaternion_to_axis_angle(matrix_to_quaternion(R));
}

at::Tensor quaternion_multiply(const at::Tensor& a, const at::Tensor& b) {
  check_last(a, 4, "quaternion_multiply");
  check_last(b, 4, "quaternion_multiply");
  auto aw = a.select(-1, 0), ax = a.select(-1, 1), ay = a.select(-1, 2), az = a.select(-1, 3);
  auto bw = b.select(-1, 0), bx = b.select(-1, 1), by = b.select(-1, 2), bz = b.select(-1, 3);
  return torch::stack({aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                       aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw},
                      -1);
}

at::Tensor matrix_to_rot6d(const at::Tensor& R) {
  check_mat(R, "matrix_to_rot6d");
  return R.narrow(-2, 0, 2).flatten(-2);
}

at::Tensor rot6d_to_matrix(const at::Tensor& d6) {
  check_last(d6, 6, "rot6d_to_matrix");
  auto a1 = d6.narrow(-1, 0, 3), a2 = d6.narrow(-1, 3, 3);
  auto b1 = a1 / a1.norm(2, -1, true).clamp_min(1e-12);
  auto b2 = a2 - (b1 * a2).sum(-1, true) * b1;
  b2 = b2 / b2.norm(2, -1, true).clamp_min(1e-12);
  auto b3 = torch::cross(b1, b2, -1);
  return torch::stack({b1, b2, b3}, -2);
}

at::Tensor rotation_z(const at::Tensor& angle) {
  auto c = torch::cos(angle), s = torch::sin(angle);
  auto o = torch::zeros_like(angle), l = torch::ones_like(angle);
  return torch::stack({c, -s, o, s, c, o, o, o, l}, -1).unflatten(-1, {3, 3});
}

at::Tensor axis_angle_heading(const at::Tensor& R) { return matrix_to_axis_angle(R).select(-1, 2); }

at::Tensor yaw_of_axis(const at::Tensor& R, const at::Tensor& body_forward) {
  check_mat(R, "yaw_of_axis");
  auto v = torch::matmul(R, body_forward.to(R.dtype()).reshape({3, 1})).squeeze(-1);
  return torch::atan2(v.select(-1, 1), v.select(-1, 0));
}

}  // namespace teach::geometry
