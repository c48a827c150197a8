// A deterministic hand-made motion on the SMPL body (a walk with arm swing, a turn, a squat),
// computed without torch: for exporter tests and viewer demos that must not need a model.
#pragma once

#include "teach/io/motion_result.h"

namespace teach::io {

MotionResult fixture_motion(int64_t frames = 90, double fps = 30);

}  // namespace teach::io
