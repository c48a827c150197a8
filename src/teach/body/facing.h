// The direction a body faces in the ground plane, from its joints: perpendicular to the hip and
// shoulder lines together (the subject's left turned a quarter turn clockwise seen from above),
// so that the pelvis's sway in a stride and the shoulders' counter-sway cancel.
#pragma once

#include <cmath>

#include "teach/body/skeleton.h"
#include "teach/core/mat3.h"

namespace teach::body {

// joints: the 22 joints of one frame (Z up). Not normalized; zero where the lines are vertical.
inline Vec3 facing_direction(const Vec3* joints) {
  const Vec3 across = (joints[kLeftHip] - joints[kRightHip]) + (joints[kLeftShoulder] - joints[kRightShoulder]);
  return {across.y, -across.x, 0};
}

// The facing's angle in degrees, counter-clockwise from +x seen from above.
inline double facing_degrees(const Vec3* joints) {
  const Vec3 f = facing_direction(joints);
  return std::atan2(f.y, f.x) * (180.0 / kPi);
}

}  // namespace teach::body
