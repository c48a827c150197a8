// Minimal double-precision 3-vectors and 3x3 matrices: enough for skeleton forward kinematics
// without pulling in torch or a linear-algebra library.
#pragma once

#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <span>

namespace teach {

struct Vec3 {
  double x = 0, y = 0, z = 0;

  double& operator[](std::size_t i) { return i == 0 ? x : (i == 1 ? y : z); }
  double operator[](std::size_t i) const { return i == 0 ? x : (i == 1 ? y : z); }

  friend Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
  friend bool operator==(const Vec3&, const Vec3&) = default;
};

inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

// Row-major 3x3 matrix; m[r * 3 + c].
struct Mat3 {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};

  static Mat3 identity() { return {}; }
  double& operator()(int r, int c) { return m[r * 3 + c]; }
  double operator()(int r, int c) const { return m[r * 3 + c]; }

  Mat3 transpose() const {
    Mat3 t;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) t(r, c) = (*this)(c, r);
    return t;
  }

  friend Mat3 operator*(const Mat3& a, const Mat3& b) {
    Mat3 p;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) p(r, c) = a(r, 0) * b(0, c) + a(r, 1) * b(1, c) + a(r, 2) * b(2, c);
    return p;
  }
  friend Vec3 operator*(const Mat3& a, const Vec3& v) {
    return {a(0, 0) * v.x + a(0, 1) * v.y + a(0, 2) * v.z, a(1, 0) * v.x + a(1, 1) * v.y + a(1, 2) * v.z,
            a(2, 0) * v.x + a(2, 1) * v.y + a(2, 2) * v.z};
  }
  friend bool operator==(const Mat3&, const Mat3&) = default;
};

// The cross-product matrix [v]x: [v]x w = v x w.
inline Mat3 skew(const Vec3& v) {
  Mat3 k;
  k.m = {0, -v.z, v.y, v.z, 0, -v.x, -v.y, v.x, 0};
  return k;
}

// Right-handed rotation by `radians` about coordinate axis 0 (X), 1 (Y) or 2 (Z).
inline Mat3 axis_rotation(int axis, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  Mat3 r;
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;  // the plane the axis rotates
  r(i, i) = c;
  r(i, j) = -s;
  r(j, i) = s;
  r(j, j) = c;
  return r;
}

// Product R(axes[0], radians[0]) * R(axes[1], radians[1]) * ...: the matrix of Euler angles
// applied in the listed order (BVH channel order), for any number of axes; the spans have equal
// length.
inline Mat3 euler_matrix(std::span<const int> axes, std::span<const double> radians) {
  assert(axes.size() == radians.size());
  Mat3 r;
  for (std::size_t k = 0; k < axes.size(); ++k) r = r * axis_rotation(axes[k], radians[k]);
  return r;
}

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double deg_to_rad(double degrees) { return degrees * (kPi / 180.0); }

}  // namespace teach
