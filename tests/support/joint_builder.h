// Hand-made joint motions for tests of what reads joints (the segmenter, the behaviour checks):
// the SMPL rest body standing in teach's Z-up world, edited, turned and moved frame by frame, so
// that every action is known by construction.
#pragma once

#include <cmath>
#include <functional>
#include <vector>

#include "teach/body/fk.h"
#include "teach/body/skeleton.h"
#include "teach/core/mat3.h"

namespace teach::test {

inline constexpr double kBuilderFps = 30;

// The SMPL rest body standing in the Z-up world (facing -y), feet on z = 0.
inline std::vector<Vec3> standing_body() {
  std::vector<Mat3> rots(body::kNumJoints);
  rots[0] = axis_rotation(0, kPi / 2);
  const auto j = body::forward_kinematics(rots, std::vector<Vec3>{{0, 0, 0}});
  double low = 1e9;
  for (const auto& p : j) low = std::min(low, p.z);
  std::vector<Vec3> out;
  for (const auto& p : j) out.push_back(p - Vec3{0, 0, low});
  return out;
}

// Builds a motion frame by frame: a pose (the standing body, edited), turned by `heading`
// degrees about the pelvis and put at `at` in the ground plane.
struct Builder {
  std::vector<Vec3> joints;
  Vec3 at{0, 0, 0};
  double heading = 0;  // degrees, counter-clockwise
  void frame(const std::vector<Vec3>& pose) {
    const Mat3 R = axis_rotation(2, heading * kPi / 180);
    const Vec3 c{pose[0].x, pose[0].y, 0};
    for (const auto& p : pose) joints.push_back(R * (p - c) + c + Vec3{at.x, at.y, 0});
  }
  Vec3 forward() const {
    const double a = (heading - 90) * kPi / 180;  // the rest body faces -y
    return {std::cos(a), std::sin(a), 0};
  }
  void stand(double seconds, const std::vector<Vec3>& pose) {
    for (int i = 0; i < int(seconds * kBuilderFps); ++i) frame(pose);
  }
  // Travels at `speed` m/s in the direction `dir_deg` from the facing (0 forward, 90 left).
  void travel(double seconds, double speed, double dir_deg, const std::vector<Vec3>& pose) {
    const Vec3 f = forward();
    const double a = dir_deg * kPi / 180;
    const Vec3 d{f.x * std::cos(a) - f.y * std::sin(a), f.x * std::sin(a) + f.y * std::cos(a), 0};
    for (int i = 0; i < int(seconds * kBuilderFps); ++i) {
      at = at + (speed / kBuilderFps) * d;
      frame(pose);
    }
  }
  void turn(double seconds, double degrees, const std::vector<Vec3>& pose) {
    const int n = int(seconds * kBuilderFps);
    for (int i = 0; i < n; ++i) {
      heading += degrees / n;
      frame(pose);
    }
  }
  // The whole body lifted on a parabola (both feet off the floor) for `seconds`.
  void jump(double seconds, double height, const std::vector<Vec3>& pose) {
    const int n = int(seconds * kBuilderFps);
    for (int i = 0; i < n; ++i) {
      const double u = (i + 0.5) / n;
      auto p = pose;
      for (auto& q : p) q.z += 4 * height * u * (1 - u);
      frame(p);
    }
  }
};

inline std::vector<Vec3> with(const std::vector<Vec3>& pose, const std::function<void(std::vector<Vec3>&)>& edit) {
  auto p = pose;
  edit(p);
  return p;
}

// The joints as frames x 22 x 3 doubles (what body::MotionResult::joints holds).
inline std::vector<double> flat_joints(const std::vector<Vec3>& joints) {
  std::vector<double> out;
  for (const auto& p : joints) out.insert(out.end(), {p.x, p.y, p.z});
  return out;
}

}  // namespace teach::test
