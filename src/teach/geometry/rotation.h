// Rotation conversions on batched torch tensors (any leading shape, float or double).
//
// Conventions (the ones of the released TEACH/TEMOS code, which follows pytorch3d):
// - matrices act on column vectors: p' = R p;
// - quaternions are (w, x, y, z), real part first; functions that return one give w >= 0;
// - axis-angle is axis * angle with angle in [0, pi];
// - rot6d is the first two ROWS of the matrix, row-major; decoding is Gram-Schmidt on them.
#pragma once

#include <ATen/core/Tensor.h>

namespace teach::geometry {

// (..., 3) -> (..., 3, 3). Exact for tiny angles (Taylor terms below 1e-4 rad).
at::Tensor axis_angle_to_matrix(const at::Tensor& aa);
// (..., 3, 3) -> (..., 3), through the standardized quaternion, angle in [0, pi].
at::Tensor matrix_to_axis_angle(const at::Tensor& R);

// (..., 3) -> (..., 4), w >= 0.
at::Tensor axis_angle_to_quaternion(const at::Tensor& aa);
// (..., 4) -> (..., 3); q need not be standardized (q and -q give the same rotation).
at::Tensor quaternion_to_axis_angle(const at::Tensor& q);

// (..., 4) -> (..., 3, 3); q is normalized first.
at::Tensor quaternion_to_matrix(const at::Tensor& q);
// (..., 3, 3) -> (..., 4), w >= 0. Picks the best-conditioned of the four solutions
// (Shepperd), so it stays accurate near 180 degrees.
at::Tensor matrix_to_quaternion(const at::Tensor& R);

// Unit length; w >= 0.
at::Tensor quaternion_normalize(const at::Tensor& q);
at::Tensor quaternion_standardize(const at::Tensor& q);
// Hamilton product a * b (the rotation b, then a).
at::Tensor quaternion_multiply(const at::Tensor& a, const at::Tensor& b);

// (..., 3, 3) -> (..., 6): rows 0 and 1.
at::Tensor matrix_to_rot6d(const at::Tensor& R);
// (..., 6) -> (..., 3, 3): b1 = n(a1), b2 = n(a2 - (b1.a2) b1), b3 = b1 x b2, as rows.
at::Tensor rot6d_to_matrix(const at::Tensor& d6);

// Rotation about +Z (the vertical axis of the AMASS world) by `angle` (...) -> (..., 3, 3).
at::Tensor rotation_z(const at::Tensor& angle);

// Heading as the released code measures it: the z component of the axis-angle of R
// (an approximation of the yaw that TEACH's canonicalization and alignment use). (...,3,3)->(...)
at::Tensor axis_angle_heading(const at::Tensor& R);
// True yaw about +Z of the body's forward axis f (a body-frame vector, e.g. +Z of SMPL):
// atan2 of the ground-plane (x, y) of R f. (..., 3, 3) -> (...).
at::Tensor yaw_of_axis(const at::Tensor& R, const at::Tensor& body_forward);

}  // namespace teach::geometry
