#include "teach/body/fk.h"

#include "teach/core/error.h"

namespace teach::body {

const Offsets& rest_offsets() {
  static const Offsets offsets = [] {
    Offsets o;
    for (int j = 0; j < kNumJoints; ++j) o[j] = {kRestOffsets[j][0], kRestOffsets[j][1], kRestOffsets[j][2]};
    return o;
  }();
  return offsets;
}

void forward_kinematics(const Mat3* rots, const Vec3& trans, Vec3* p, Mat3* global, const Offsets& off) {
  std::array<Mat3, kNumJoints> local_G;
  Mat3* G = global ? global : local_G.data();
  G[0] = rots[0];
  p[0] = trans + off[0];
  for (int i = 1; i < kNumJoints; ++i) {
    const int par = kParents[i];
    G[i] = G[par] * rots[i];
    p[i] = p[par] + G[par] * off[i];
  }
}

std::vector<Vec3> forward_kinematics(std::span<const Mat3> rots, std::span<const Vec3> trans, const Offsets& off) {
  if (rots.size() != trans.size() * kNumJoints)
    throw Error("forward_kinematics: " + std::to_string(rots.size()) + " rotations for " +
                std::to_string(trans.size()) + " frames (expected 22 per frame)");
  std::vector<Vec3> joints(rots.size());
  for (size_t t = 0; t < trans.size(); ++t)
    forward_kinematics(&rots[t * kNumJoints], trans[t], &joints[t * kNumJoints], nullptr, off);
  return joints;
}

}  // namespace teach::body
