#include "teach/io/fixture_motion.h"

#include <cmath>

#include "teach/body/skeleton.h"
#include "teach/core/mat3.h"

namespace teach::io {

MotionResult fixture_motion(int64_t frames, double fps) {
  MotionResult m;
  m.fps = fps;
  m.frames = frames;
  m.rots.resize(size_t(frames * 22 * 9));
  m.transl.resize(size_t(frames * 3));
  m.joints.resize(size_t(frames * 22 * 3));
  const int64_t half = frames / 2;
  m.texts = {"walk forward", "turn and squat"};
  m.lengths = {half, frames - half};
  for (int64_t t = 0; t < frames; ++t) {
    const double ph = 2 * M_PI * double(t) / 30.0;
    std::array<Mat3, 22> R;
    // Root: stand up in the Z-up world (+90 deg about X), turning slowly in the second half.
    const double yaw = t < half ? 0.0 : 0.03 * double(t - half);
    R[0] = axis_rotation(2, yaw) * axis_rotation(0, M_PI / 2);
    R[body::kLeftHip] = axis_rotation(0, 0.4 * std::sin(ph));
    R[body::kRightHip] = axis_rotation(0, -0.4 * std::sin(ph));
    R[body::kLeftKnee] = axis_rotation(0, 0.3 + 0.3 * std::sin(ph));
    R[body::kRightKnee] = axis_rotation(0, 0.3 - 0.3 * std::sin(ph));
    R[body::kLeftShoulder] = axis_rotation(2, -1.2) * axis_rotation(0, -0.4 * std::sin(ph));
    R[body::kRightShoulder] = axis_rotation(2, 1.2) * axis_rotation(0, 0.4 * std::sin(ph));
    R[body::kLeftElbow] = axis_rotation(1, 0.3);
    R[body::kRightElbow] = axis_rotation(1, -0.3);
    const double x = t < half ? 0.02 * double(t) : 0.02 * double(half);
    const double squat = t < half ? 0.0 : 0.15 * (1 - std::cos(2 * M_PI * double(t - half) / double(frames - half)));
    const Vec3 tr{0.0, -x, 0.92 - squat};
    // Forward kinematics on the rest offsets.
    std::array<Mat3, 22> G;
    std::array<Vec3, 22> p;
    for (int j = 0; j < 22; ++j) {
      const auto& o = body::kRestOffsets[j];
      const Vec3 off{o[0], o[1], o[2]};
      const int par = body::kParents[j];
      if (par < 0) {
        G[j] = R[j];
        p[j] = tr + off;
      } else {
        G[j] = G[par] * R[j];
        p[j] = p[par] + G[par] * off;
      }
      for (int k = 0; k < 9; ++k) m.rots[size_t((t * 22 + j) * 9 + k)] = R[j].m[k];
      for (int k = 0; k < 3; ++k) m.joints[size_t((t * 22 + j) * 3 + k)] = p[j][k];
    }
    for (int k = 0; k < 3; ++k) m.transl[size_t(t * 3 + k)] = tr[k];
  }
  return m;
}

}  // namespace teach::io
