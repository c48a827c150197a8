// Forward kinematics on the SMPL body skeleton (DEFINITIONS §1).
#pragma once

#include <array>
#include <span>
#include <vector>

#include "teach/body/skeleton.h"
#include "teach/core/mat3.h"

namespace teach::body {

using Offsets = std::array<Vec3, kNumJoints>;

// The rest offsets of skeleton.h.
const Offsets& rest_offsets();

// One frame: rots[22] = global root orientation then 21 local rotations; trans = root
// translation. G[0] = R[0], p[0] = trans + offset[0]; G[i] = G[parent] R[i],
// p[i] = p[parent] + G[parent] offset[i]. `global` (22 entries) receives the world
// orientations when given. `offsets` poses a scaled skeleton.
void forward_kinematics(const Mat3* rots, const Vec3& trans, Vec3* joints, Mat3* global = nullptr,
                        const Offsets& offsets = rest_offsets());

// Every frame of a motion: rots (T x 22), trans (T) -> joints (T x 22).
std::vector<Vec3> forward_kinematics(std::span<const Mat3> rots, std::span<const Vec3> trans,
                                     const Offsets& offsets = rest_offsets());

}  // namespace teach::body
