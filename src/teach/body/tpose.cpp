#include "teach/body/tpose.h"

#include <cmath>
#include <numbers>

#include "teach/body/skeleton.h"
#include "teach/core/error.h"

namespace teach::body {
namespace {

Vec3 unit(const Vec3& v) {
  const double n = norm(v);
  return n > 0 ? (1 / n) * v : Vec3{};
}

}  // namespace

bool is_tpose(std::span<const Vec3> j, double max_tilt_deg) {
  if (j.size() != size_t(kNumJoints)) throw Error("is_tpose: a frame has 22 joints");
  const double max_rise = std::sin(max_tilt_deg * std::numbers::pi / 180);
  // The shoulder line, right to left; each arm must point outwards along it.
  const Vec3 across = unit(j[kLeftShoulder] - j[kRightShoulder]);
  const struct {
    int shoulder, elbow, wrist;
    double side;
  } arms[] = {{kLeftShoulder, kLeftElbow, kLeftWrist, 1}, {kRightShoulder, kRightElbow, kRightWrist, -1}};
  for (const auto& a : arms)
    for (const Vec3 bone : {j[a.elbow] - j[a.shoulder], j[a.wrist] - j[a.elbow]}) {
      const Vec3 d = unit(bone);
      if (std::abs(d.z) > max_rise || a.side * dot(d, across) < std::cos(max_tilt_deg * std::numbers::pi / 180))
        return false;
    }
  return true;
}

int64_t leading_tpose_frames(std::span<const Vec3> joints, int64_t min_frames) {
  if (joints.size() % kNumJoints) throw Error("leading_tpose_frames: joints must be frames x 22");
  const int64_t T = int64_t(joints.size() / kNumJoints);
  int64_t n = 0;
  while (n < T && is_tpose(joints.subspan(size_t(n * kNumJoints), kNumJoints))) ++n;
  return n >= min_frames ? n : 0;
}

}  // namespace teach::body
