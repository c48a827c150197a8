#include "teach/geometry/slerp.h"

#include <algorithm>
#include <cmath>

#include "teach/core/error.h"

namespace teach::geometry {
namespace {

Quat unit(const Quat& q) {
  const double n = std::max(std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z), 1e-12);
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}

}  // namespace

Quat slerp(const Quat& q0_in, const Quat& q1_in, double t) {
  const Quat q0 = unit(q0_in);
  Quat q1 = unit(q1_in);
  double d = q0.w * q1.w + q0.x * q1.x + q0.y * q1.y + q0.z * q1.z;
  // q and -q are the same rotation: take the shorter arc.
  if (d < 0) q1 = {-q1.w, -q1.x, -q1.y, -q1.z};
  d = std::abs(d);
  double w0, w1;
  if (1.0 - d < 0.01) {
    w0 = 1.0 - t, w1 = t;
  } else {
    const double omega = std::acos(d), s = std::sin(omega);
    w0 = std::sin((1.0 - t) * omega) / s, w1 = std::sin(t * omega) / s;
  }
  return unit({w0 * q0.w + w1 * q1.w, w0 * q0.x + w1 * q1.x, w0 * q0.y + w1 * q1.y, w0 * q0.z + w1 * q1.z});
}

std::vector<double> slerp_weights(int W) {
  if (W < 0) throw Error("slerp_weights: W must be >= 0, got " + std::to_string(W));
  // torch::linspace(0, 1, W + 2)[1:-1]: step 1 / (W + 1), the second half computed from the end.
  std::vector<double> w(static_cast<size_t>(W));
  const int n = W + 2;
  const double step = 1.0 / double(n - 1);
  for (int i = 1; i <= W; ++i) w[size_t(i - 1)] = i < n / 2 ? step * i : 1.0 - step * (n - 1 - i);
  return w;
}

}  // namespace teach::geometry
