#include "teach/eval/plausibility.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "teach/core/error.h"

namespace teach::eval {
namespace {
constexpr int kFeet[] = {10, 11};  // SMPL left_foot, right_foot (the toe bases)
}

void PlausibilityAccumulator::add(const JointSeq& j) {
  if (j.frames < 2) throw Error("plausibility needs motions of at least 2 frames, got " + std::to_string(j.frames));
  ++motions_;
  for (int f : kFeet)
    for (int64_t t = 0; t + 1 < j.frames; ++t) {
      ++foot_frames_;
      // A step counts as contact when the foot is low at both ends of it.
      if (j.at(t, f, 1) >= contact_ || j.at(t + 1, f, 1) >= contact_) continue;
      ++contact_steps_;
      skate_sum_ += std::hypot(j.at(t + 1, f, 0) - j.at(t, f, 0), j.at(t + 1, f, 2) - j.at(t, f, 2)) * fps_;
    }
  std::vector<double> lowest(size_t(j.frames));
  for (int64_t t = 0; t < j.frames; ++t) {
    lowest[t] = j.at(t, 0, 1);
    for (int k = 1; k < kJoints; ++k) lowest[t] = std::min(lowest[t], j.at(t, k, 1));
    const double depth = std::max(0.0, -lowest[t]);
    pen_sum_ += depth;
    pen_max_ = std::max(pen_max_, depth);
    ++frames_;
  }
  const int64_t max_flight = static_cast<int64_t>(std::lround(kMaxFlightSeconds * fps_));
  for (int64_t t = 0; t < j.frames;) {
    int64_t e = t;
    while (e < j.frames && lowest[e] > kFloatHeight) ++e;
    if (e - t > max_flight)
      for (int64_t s = t; s < e; ++s) float_sum_ += lowest[s], ++float_frames_;
    t = e == t ? t + 1 : e;
  }
  for (double v : jerk_curve(j)) jerk_sum_ += v, ++jerk_frames_;
  for (int64_t t = 0; t + 1 < j.frames; ++t, ++root_steps_)
    root_sum_ += std::hypot(j.at(t + 1, 0, 0) - j.at(t, 0, 0), j.at(t + 1, 0, 2) - j.at(t, 0, 2)) * fps_;
}

Plausibility PlausibilityAccumulator::result() const {
  if (motions_ == 0) throw Error("no motions were scored for plausibility");
  Plausibility p;
  p.skating = contact_steps_ ? skate_sum_ / static_cast<double>(contact_steps_) : 0.0;
  p.contact_fraction = static_cast<double>(contact_steps_) / static_cast<double>(foot_frames_);
  p.penetration = pen_sum_ / static_cast<double>(frames_);
  p.penetration_max = pen_max_;
  p.mean_jerk = jerk_frames_ ? jerk_sum_ / static_cast<double>(jerk_frames_) : 0.0;
  p.root_speed = root_sum_ / static_cast<double>(root_steps_);
  p.floating_fraction = static_cast<double>(float_frames_) / static_cast<double>(frames_);
  p.floating_mean = float_frames_ ? float_sum_ / static_cast<double>(float_frames_) : 0.0;
  return p;
}

}  // namespace teach::eval
