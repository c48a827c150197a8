#include "teach/body/foot_strikes.h"

#include <algorithm>
#include <cmath>

#include "teach/body/contact.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"

namespace teach::body {

std::vector<int64_t> foot_strikes(std::span<const Vec3> joints, int foot, double fps, const StrikeOptions& opt) {
  if (joints.size() % kNumJoints != 0) throw Error("foot strikes: joints are not frames x 22");
  if (foot < 0 || foot >= kNumJoints) throw Error("foot strikes: no joint " + std::to_string(foot));
  if (!(fps > 0)) throw Error("foot strikes: fps must be positive");
  const int64_t T = int64_t(joints.size() / kNumJoints);
  auto at = [&](int64_t t) { return joints[size_t(t * kNumJoints + foot)]; };
  std::vector<double> speed(static_cast<size_t>(T), 0.0), height(static_cast<size_t>(T), 0.0);
  for (int64_t t = 0; t < T; ++t) {
    // Central differences inside, one-sided at the ends.
    const int64_t a = std::max<int64_t>(0, t - 1), b = std::min<int64_t>(T - 1, t + 1);
    if (b > a) speed[size_t(t)] = norm(at(b) - at(a)) * fps / double(b - a);
    height[size_t(t)] = at(t).z;
  }
  const auto contact = slow_near_floor(speed, height, fps, {opt.contact_speed, opt.contact_margin, opt.window_seconds});
  std::vector<int64_t> out;
  int64_t swing = 0;  // frames out of contact before t; none known before the first frame
  for (int64_t t = 0; t < T; ++t) {
    if (!contact[size_t(t)]) {
      ++swing;
      continue;
    }
    int64_t run = 0;
    while (t + run < T && contact[size_t(t + run)]) ++run;
    if (swing >= opt.min_swing_frames && run >= opt.min_contact_frames) out.push_back(t);
    if (run >= opt.min_contact_frames) swing = 0;  // a blip of contact does not end a swing
    t += run - 1;
  }
  return out;
}

}  // namespace teach::body
