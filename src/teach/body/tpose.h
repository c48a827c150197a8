// Calibration poses at the start of a capture: many BVH files begin with the actor holding a
// T-pose (arms straight out to the sides) before the motion starts. Those frames are not part
// of the action the clip's text describes, so `teach prepare` drops them.
#pragma once

#include <cstdint>
#include <span>

#include "teach/core/mat3.h"

namespace teach::body {

// Whether one frame (22 SMPL joints, Z up) is a T-pose: both upper arms and forearms within
// max_tilt_deg of horizontal and pointing away from the body along the shoulder line.
bool is_tpose(std::span<const Vec3> frame_joints, double max_tilt_deg = 25);

// The number of leading frames of joints (frames x 22) that are T-poses, when they last at
// least min_frames (shorter runs are arm movements, not a calibration pose); else 0.
int64_t leading_tpose_frames(std::span<const Vec3> joints, int64_t min_frames = 10);

}  // namespace teach::body
