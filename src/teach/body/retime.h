// Playing a motion faster or slower at the same frame rate (issue 19: the speed augmentation,
// more motion per text from the clips there are).
#pragma once

#include <string_view>

#include "teach/body/motion.h"

namespace teach::body {

// The speeds retime_motion takes (and `teach prepare --speed`).
inline constexpr double kMinRetimeSpeed = 0.25, kMaxRetimeSpeed = 4;

// Throws teach::Error "<what>: speed must be in [0.25, 4], got <speed>" outside those bounds.
void check_retime_speed(double speed, std::string_view what);

// The motion played `speed` times as fast: frame k is the source at time k * speed (in source
// frames), each rotation slerped (geometry/slerp.h) and the translation interpolated linearly
// between the two source frames around it. floor((frames - 1) / speed) + 1 frames (the quotient
// taken as exact where rounding leaves it a hair under a whole number: 162 / 0.9 is 180), so the
// last frame lies within the source. Throws teach::Error for a speed outside the bounds above or
// a motion without frames or without 22 rotations per frame.
Motion retime_motion(const Motion& m, double speed);

}  // namespace teach::body
