// A motion on the 22-joint SMPL body in teach's Z-up world: per frame the global root
// orientation and 21 local rotations (rots[t * 22 + j]) and the root translation.
#pragma once

#include <cstdint>
#include <vector>

#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/core/mat3.h"

namespace teach::body {

struct Motion {
  std::vector<Mat3> rots;   // frames x 22
  std::vector<Vec3> trans;  // frames
  int64_t frames() const { return static_cast<int64_t>(trans.size()); }
  // Frames [begin, begin + n).
  Motion slice(int64_t begin, int64_t n) const {
    if (begin < 0 || n < 0 || begin + n > frames()) throw Error("motion: frame range outside the motion");
    Motion out;
    out.rots.assign(rots.begin() + begin * kNumJoints, rots.begin() + (begin + n) * kNumJoints);
    out.trans.assign(trans.begin() + begin, trans.begin() + begin + n);
    return out;
  }
};

}  // namespace teach::body
