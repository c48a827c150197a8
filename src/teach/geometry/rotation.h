// Rotation conversions on single rotations in double precision (no tensor library).
//
// Conventions (the ones of the released TEACH/TEMOS code, which follows pytorch3d):
// - matrices act on column vectors: p' = R p;
// - quaternions are (w, x, y, z), real part first; functions that return one give w >= 0;
// - axis-angle is axis * angle with angle in [0, pi];
// - rot6d is the first two ROWS of the matrix, row-major; decoding is Gram-Schmidt on them.
#pragma once

#include <array>

#include "teach/core/mat3.h"

namespace teach::geometry {

struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
  friend bool operator==(const Quat&, const Quat&) = default;
};

// Exact for tiny angles (Taylor terms below 1e-4 rad).
Mat3 axis_angle_to_matrix(const Vec3& aa);
// Through the standardized quaternion, angle in [0, pi].
Vec3 matrix_to_axis_angle(const Mat3& R);

// w >= 0.
Quat axis_angle_to_quaternion(const Vec3& aa);
// q need not be standardized (q and -q give the same rotation).
Vec3 quaternion_to_axis_angle(const Quat& q);

// q is normalized first.
Mat3 quaternion_to_matrix(const Quat& q);
// w >= 0. Picks the best-conditioned of the four solutions (Shepperd), so it stays accurate
// near 180 degrees.
Quat matrix_to_quaternion(const Mat3& R);

// Unit length; w >= 0.
Quat quaternion_normalize(const Quat& q);
Quat quaternion_standardize(const Quat& q);
// Hamilton product a * b (the rotation b, then a).
Quat quaternion_multiply(const Quat& a, const Quat& b);

// Rows 0 and 1.
std::array<double, 6> matrix_to_rot6d(const Mat3& R);
// Gram-Schmidt: b1 = n(a1), b2 = n(a2 - (b1.a2) b1), b3 = b1 x b2, as the rows of a rotation;
// a norm under `eps` counts as eps (degenerate input stays finite).
Mat3 orthonormal_rows(const Vec3& a1, const Vec3& a2, double eps = 1e-12);
// orthonormal_rows of the two rows d6 holds (6 numbers).
template <class T>
Mat3 rot6d_to_matrix(const T* d6);

// Rotation about +Z (the vertical axis of the AMASS world) by `angle`.
Mat3 rotation_z(double angle);

// Heading as the released code measures it: the z component of the axis-angle of R (an
// approximation of the yaw that TEACH's canonicalization and alignment use).
double axis_angle_heading(const Mat3& R);
// True yaw about +Z of the body's forward axis f (a body-frame vector, e.g. +Z of SMPL):
// atan2 of the ground-plane (x, y) of R f.
double yaw_of_axis(const Mat3& R, const Vec3& body_forward);

}  // namespace teach::geometry
