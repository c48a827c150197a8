#include "teach/body/mirror.h"

#include <string>

#include "teach/body/fk.h"
#include "teach/core/error.h"

namespace teach::body {

namespace {

// W R M with W = M = diag(-1, 1, 1): row 0 and column 0 change sign (entry (0, 0) twice).
Mat3 reflect_root(const Mat3& R) {
  Mat3 out = R;
  out(0, 1) = -R(0, 1);
  out(0, 2) = -R(0, 2);
  out(1, 0) = -R(1, 0);
  out(2, 0) = -R(2, 0);
  return out;
}

Vec3 reflect_x(const Vec3& v) { return {-v.x, v.y, v.z}; }

}  // namespace

Mat3 mirror_rotation(const Mat3& R) {
  // M R M: the same sign pattern as W R M, since W and M are the same matrix in their frames.
  return reflect_root(R);
}

Motion mirror_motion(const Motion& m) {
  const int64_t T = m.frames();
  if (m.rots.size() != size_t(T) * kNumJoints)
    throw Error("mirror_motion: " + std::to_string(m.rots.size()) + " rotations for " + std::to_string(T) +
                " frames (expected 22 per frame)");
  // FK places the pelvis at trans + offset[0] (the offset is not rotated, skeleton.h), so the
  // mirrored pelvis W (trans + off0) needs trans' = W (trans + off0) - off0.
  const Vec3& off0 = rest_offsets()[0];
  Motion out;
  out.rots.resize(m.rots.size());
  out.trans.resize(m.trans.size());
  for (int64_t t = 0; t < T; ++t) {
    const Mat3* R = &m.rots[size_t(t) * kNumJoints];
    Mat3* Rm = &out.rots[size_t(t) * kNumJoints];
    Rm[0] = reflect_root(R[0]);
    for (int j = 1; j < kNumJoints; ++j) Rm[j] = mirror_rotation(R[kMirrorJoints[j]]);
    out.trans[size_t(t)] = reflect_x(m.trans[size_t(t)] + off0) - off0;
  }
  return out;
}

}  // namespace teach::body
