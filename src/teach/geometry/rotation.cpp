#include "teach/geometry/rotation.h"

#include <algorithm>
#include <cmath>

namespace teach::geometry {
namespace {

// sin(angle/2)/angle, with its Taylor series where angle is tiny.
double sin_half_over_angle(double angle) {
  return std::abs(angle) < 1e-4 ? 0.5 - angle * angle / 48.0 : std::sin(0.5 * angle) / angle;
}

Quat scale(const Quat& q, double s) { return {q.w * s, q.x * s, q.y * s, q.z * s}; }

}  // namespace

Mat3 axis_angle_to_matrix(const Vec3& aa) {
  const double theta2 = dot(aa, aa), theta = std::sqrt(theta2);
  // R = I + a K + b K^2 with K = [aa]x, a = sin t / t, b = (1 - cos t) / t^2.
  double a, b;
  if (theta < 1e-4) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / (theta * theta);
  }
  const Mat3 K = skew(aa), K2 = K * K;
  Mat3 R;
  for (int i = 0; i < 9; ++i) R.m[i] = (i % 4 == 0 ? 1.0 : 0.0) + a * K.m[i] + b * K2.m[i];
  return R;
}

Quat quaternion_standardize(const Quat& q) { return q.w < 0 ? scale(q, -1) : q; }

Quat quaternion_normalize(const Quat& q) {
  const double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  return quaternion_standardize(scale(q, 1.0 / std::max(n, 1e-12)));
}

Quat axis_angle_to_quaternion(const Vec3& aa) {
  const double angle = norm(aa), s = sin_half_over_angle(angle);
  return quaternion_standardize({std::cos(0.5 * angle), aa.x * s, aa.y * s, aa.z * s});
}

Vec3 quaternion_to_axis_angle(const Quat& q_in) {
  const Quat q = quaternion_standardize(q_in);
  const Vec3 xyz{q.x, q.y, q.z};
  const double half = std::atan2(norm(xyz), q.w);
  return (1.0 / sin_half_over_angle(2.0 * half)) * xyz;
}

Mat3 quaternion_to_matrix(const Quat& q_in) {
  const double n = std::sqrt(q_in.w * q_in.w + q_in.x * q_in.x + q_in.y * q_in.y + q_in.z * q_in.z);
  const Quat q = scale(q_in, 1.0 / std::max(n, 1e-12));
  const double w = q.w, x = q.x, y = q.y, z = q.z;
  Mat3 R;
  R.m = {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
         2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
         2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
  return R;
}

Quat matrix_to_quaternion(const Mat3& R) {
  const double m00 = R(0, 0), m11 = R(1, 1), m22 = R(2, 2);
  // 4 * (w^2, x^2, y^2, z^2); each candidate row is 4 * q_k * q, so dividing by 2 * sqrt(4 q_k^2)
  // gives q. The largest q_k is the best-conditioned divisor.
  const std::array<double, 4> q_abs = {
      std::sqrt(std::max(0.0, 1 + m00 + m11 + m22)), std::sqrt(std::max(0.0, 1 + m00 - m11 - m22)),
      std::sqrt(std::max(0.0, 1 - m00 + m11 - m22)), std::sqrt(std::max(0.0, 1 - m00 - m11 + m22))};
  const double a = R(2, 1) - R(1, 2), b = R(0, 2) - R(2, 0), c = R(1, 0) - R(0, 1);
  const double d = R(1, 0) + R(0, 1), e = R(0, 2) + R(2, 0), f = R(2, 1) + R(1, 2);
  const int k = int(std::max_element(q_abs.begin(), q_abs.end()) - q_abs.begin());  // first of ties
  const double sq = q_abs[k] * q_abs[k];
  const std::array<Quat, 4> cands = {Quat{sq, a, b, c}, Quat{a, sq, d, e}, Quat{b, d, sq, f}, Quat{c, e, f, sq}};
  return quaternion_normalize(scale(cands[k], 1.0 / (2.0 * std::max(q_abs[k], 0.1))));
}

Vec3 matrix_to_axis_angle(const Mat3& R) { return quaternion_to_axis_angle(matrix_to_quaternion(R)); }

Quat quaternion_multiply(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

std::array<double, 6> matrix_to_rot6d(const Mat3& R) { return {R.m[0], R.m[1], R.m[2], R.m[3], R.m[4], R.m[5]}; }

Mat3 orthonormal_rows(const Vec3& a1, const Vec3& a2, double eps) {
  const Vec3 b1 = (1.0 / std::max(norm(a1), eps)) * a1;
  Vec3 b2 = a2 - dot(b1, a2) * b1;
  b2 = (1.0 / std::max(norm(b2), eps)) * b2;
  const Vec3 b3 = cross(b1, b2);
  Mat3 R;
  R.m = {b1.x, b1.y, b1.z, b2.x, b2.y, b2.z, b3.x, b3.y, b3.z};
  return R;
}

template <class T>
Mat3 rot6d_to_matrix(const T* d6) {
  return orthonormal_rows({double(d6[0]), double(d6[1]), double(d6[2])}, {double(d6[3]), double(d6[4]), double(d6[5])});
}
template Mat3 rot6d_to_matrix<float>(const float*);
template Mat3 rot6d_to_matrix<double>(const double*);

Mat3 rotation_z(double angle) { return axis_rotation(2, angle); }

double axis_angle_heading(const Mat3& R) { return matrix_to_axis_angle(R).z; }

double yaw_of_axis(const Mat3& R, const Vec3& body_forward) {
  const Vec3 v = R * body_forward;
  return std::atan2(v.y, v.x);
}

}  // namespace teach::geometry
