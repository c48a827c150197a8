// TEACH's 135-D motion features ("rfeats", SPEC §2):
//   [root_height (1), canonical xy velocity (2), rot6d of 22 joints (132)]
// computed in the AMASS world (Z up) at 30 fps. Inputs may carry leading batch dimensions:
// rots (..., T, 22, 3, 3), trans (..., T, 3), features (..., T, 135).
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <vector>

namespace teach::features {

inline constexpr int kFeatureDim = 135;

// A motion on the SMPL skeleton: global root orientation + 21 local rotations, root translation.
struct Motion {
  at::Tensor rots;   // (..., T, 22, 3, 3)
  at::Tensor trans;  // (..., T, 3)
};

// Forward transform (unnormalized). With `canonicalize`, the motion is turned about the
// vertical so that its first frame faces the canonical heading (see canonical_turn).
at::Tensor motion_to_features(const Motion& m, bool canonicalize = true);

// Inverse transform of unnormalized features: trajectory = cumsum(velocity) started at 0,
// height from the feature, rotations by Gram-Schmidt. The root stays in the canonical frame.
Motion features_to_motion(const at::Tensor& feats);

// The turn R = Rz(aa_z(G0 of frame 0) + pi/2) of the released code; (..., 3, 3).
// The axis-angle z is an approximation of the heading that the released code makes.
at::Tensor canonical_turn(const Motion& m);

// What features_to_motion(motion_to_features(m)) reproduces: G0 <- R^T G0,
// trajectory <- R2^T (xy - xy[0]), height unchanged.
Motion canonicalize(const Motion& m);

// Per-frame ground-plane velocity with vel[0] = 0; xy (..., T, 2).
at::Tensor trajectory_velocity(const at::Tensor& xy);

// The 135 dimension names ("root_height(transl_z)", "vel_x(transl,canonical)", ...,
// "right_wrist.R[1][2]"), as in the released statistics file.
const std::vector<std::string>& feature_names();

}  // namespace teach::features
