// A generated (or loaded) motion on the 22-joint SMPL body, as every exporter takes it. Plain
// C++ (no torch) so exporters and viewers build without it.
//
// World: teach's Z-up AMASS world, metres, `fps` frames per second. Exporters that need Y up
// (BVH, glTF, three.js) convert with body::kZupToYup.
#pragma once

#include "teach/teach.hpp"

namespace teach::body {

// The public API's motion (teach/teach.hpp): what generation makes and every exporter writes.
using MotionResult = teach::Motion;

// Checks sizes and finiteness; throws teach::Error naming the problem.
void validate(const MotionResult& m);

}  // namespace teach::body
