// Batched forward kinematics on the SMPL body skeleton (SPEC §1).
#pragma once

#include <ATen/core/Tensor.h>

namespace teach::body {

// The rest offsets of skeleton.h as a (22, 3) tensor.
at::Tensor rest_offsets(at::ScalarType dtype);

struct FkResult {
  at::Tensor joints;    // (..., 22, 3) world positions
  at::Tensor global_R;  // (..., 22, 3, 3) world orientations
};

// rots (..., 22, 3, 3): global root orientation then 21 local rotations; trans (..., 3).
// G[0] = R[0], p[0] = trans + offset[0]; G[i] = G[parent] R[i], p[i] = p[parent] + G[parent] offset[i].
// `offsets` defaults to the SMPL rest offsets; pass another (22, 3) to pose a scaled skeleton.
FkResult forward_kinematics_full(const at::Tensor& rots, const at::Tensor& trans,
                                 const at::Tensor& offsets = {});
// Positions only.
at::Tensor forward_kinematics(const at::Tensor& rots, const at::Tensor& trans,
                              const at::Tensor& offsets = {});

}  // namespace teach::body
