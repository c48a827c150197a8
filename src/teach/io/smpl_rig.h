// The SMPL skeleton as the Y-up exporters (BVH, glTF) rig it; shared by bvh_export and
// gltf_export, no torch.
//
// teach's world is Z-up (AMASS); BVH and glTF are Y-up. With C = body::kZupToYup, the exported
// world positions are C * joints. The rest offsets (DEFINITIONS §1) already live in SMPL's Y-up body
// frame (+X the subject's left, +Z forward), and the AMASS root orientation R_0 contains the
// turn that stands that frame up in the Z-up world. So the Y-up rig keeps the rest offsets as
// they are (the rest pose is an upright T-pose facing +Z), gives the root the world rotation
// C * R_0 and keeps every other joint's local rotation R_j: then G'_j = C * G_j for every joint,
// and p'_j = p'_parent + G'_parent * offset_j = C * p_j.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "teach/body/motion_result.h"
#include "teach/body/skeleton.h"
#include "teach/core/mat3.h"

namespace teach::io::rig {

inline Mat3 zup_to_yup() {
  Mat3 c;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c(r, k) = body::kZupToYup[r][k];
  return c;
}

// A Z-up world point in the Y-up world.
inline Vec3 to_yup(const Vec3& p) { return zup_to_yup() * p; }

inline Vec3 rest_offset(int j) {
  const auto& o = body::kRestOffsets[size_t(j)];
  return {o[0], o[1], o[2]};
}

// Joint j's rotation at frame t in the Y-up rig: the world rotation for the root, the local
// rotation (relative to its parent) for the others.
inline Mat3 yup_rotation(const body::MotionResult& m, int64_t t, int j) {
  Mat3 r;
  const double* p = &m.rots[size_t((t * body::kNumJoints + j) * 9)];
  for (int k = 0; k < 9; ++k) r.m[size_t(k)] = p[k];
  return j == 0 ? zup_to_yup() * r : r;
}

// The pelvis (root) world position at frame t in the Y-up world.
inline Vec3 yup_root_position(const body::MotionResult& m, int64_t t) {
  const auto p = m.joint(t, 0);
  return to_yup({p[0], p[1], p[2]});
}

// Where a leaf joint's segment ends (BVH End Site, the tip of the mesh's last box), from the
// joint, in the rest frame; nullopt for joints with children.
inline std::optional<Vec3> end_site(int j) {
  switch (j) {
    case body::kHead:
      return Vec3{0.0, 0.12, 0.0};
    case body::kLeftFoot:
    case body::kRightFoot:
      return Vec3{0.0, -0.02, 0.06};
    case body::kLeftWrist:
      return Vec3{0.09, 0.0, 0.0};
    case body::kRightWrist:
      return Vec3{-0.09, 0.0, 0.0};
    default:
      return std::nullopt;
  }
}

// Rest-pose world positions (Y-up; all rotations identity, pelvis at rest offset 0).
inline std::array<Vec3, body::kNumJoints> rest_positions() {
  std::array<Vec3, body::kNumJoints> p;
  for (int j = 0; j < body::kNumJoints; ++j) {
    const int par = body::kParents[size_t(j)];
    p[size_t(j)] = par < 0 ? rest_offset(j) : p[size_t(par)] + rest_offset(j);
  }
  return p;
}

// Joints in depth-first order (a parent before its children, children by index), as a BVH
// hierarchy lists them.
inline std::vector<int> depth_first_order() {
  std::vector<int> order;
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    order.push_back(j);
    for (int c = body::kNumJoints - 1; c > j; --c)
      if (body::kParents[size_t(c)] == j) stack.push_back(c);
  }
  return order;
}

}  // namespace teach::io::rig
