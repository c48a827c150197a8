// Quaternion slerp with the rules of TEACH's transition smoothing (DEFINITIONS §6.2).
#pragma once

#include <vector>

#include "teach/geometry/rotation.h"

namespace teach::geometry {

// Interpolates between q0 and q1 at t. Both are normalized; if their dot is negative q1 is
// negated (shorter arc); where 1 - dot < 0.01 the normalized lerp is used instead of the sine
// formula.
Quat slerp(const Quat& q0, const Quat& q1, double t);

// The W interior weights of linspace(0, 1, W + 2): the frames strictly between the two ends.
std::vector<double> slerp_weights(int W);

}  // namespace teach::geometry
