#include "teach/body/retime.h"

#include <cmath>
#include <string>

#include "teach/core/error.h"
#include "teach/geometry/slerp.h"

namespace teach::body {

void check_retime_speed(double speed, std::string_view what) {
  static_assert(kMinRetimeSpeed == 0.25 && kMaxRetimeSpeed == 4, "the message below names the bounds");
  if (!(speed >= kMinRetimeSpeed && speed <= kMaxRetimeSpeed))
    throw Error(std::string(what) + ": speed must be in [0.25, 4], got " + std::to_string(speed));
}

Motion retime_motion(const Motion& m, double speed) {
  check_retime_speed(speed, "retime");
  const int64_t F = m.frames();
  if (F == 0 || int64_t(m.rots.size()) != F * kNumJoints)
    throw Error("retime: the motion needs at least one frame and 22 rotations per frame");
  const int64_t T = int64_t(std::floor(double(F - 1) / speed + 1e-9)) + 1;
  Motion out;
  out.rots.reserve(size_t(T * kNumJoints));
  out.trans.reserve(size_t(T));
  for (int64_t k = 0; k < T; ++k) {
    const double t = double(k) * speed;
    const int64_t f0 = std::min(int64_t(std::floor(t)), F - 1), f1 = std::min(f0 + 1, F - 1);
    const double w = t - double(f0);
    const Vec3 &a = m.trans[size_t(f0)], &b = m.trans[size_t(f1)];
    out.trans.push_back({a.x + w * (b.x - a.x), a.y + w * (b.y - a.y), a.z + w * (b.z - a.z)});
    for (int j = 0; j < kNumJoints; ++j) {
      const Mat3& r0 = m.rots[size_t(f0 * kNumJoints + j)];
      if (w == 0 || f0 == f1) {
        out.rots.push_back(r0);
        continue;
      }
      const Mat3& r1 = m.rots[size_t(f1 * kNumJoints + j)];
      out.rots.push_back(geometry::quaternion_to_matrix(
          geometry::slerp(geometry::matrix_to_quaternion(r0), geometry::matrix_to_quaternion(r1), w)));
    }
  }
  return out;
}

}  // namespace teach::body
