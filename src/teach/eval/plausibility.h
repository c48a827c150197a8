// Physical plausibility of a motion against the real data (issue: shipped model card): foot
// skating, floor penetration and mean jerk, on joints in Y up, metres, with the floor at y = 0
// (teach prepare puts the real clips' feet on it; generated heights come from the model).
#pragma once

#include <cstdint>

#include "teach/eval/metrics.h"

namespace teach::eval {

struct Plausibility {
  double skating = 0;           // mean horizontal speed (m/s) of a foot joint while it is within 5 cm of the floor
  double contact_fraction = 0;  // share of foot-frames within 5 cm of the floor
  double penetration = 0;       // mean over frames of the depth (m) of the lowest joint below the floor (0 when above)
  double penetration_max = 0;   // deepest (m)
  double mean_jerk = 0;         // mean of jerk_curve over every frame (m / frame^3)
  double root_speed = 0;        // mean horizontal pelvis speed (m/s): how much the motion travels
  // Floating: frames whose lowest joint stays more than 2 cm above the floor for longer than
  // 1 s (shorter airborne runs are flight phases: a 1 s flight is a 1.2 m jump).
  double floating_fraction = 0;  // share of frames
  double floating_mean = 0;      // mean height (m) of the lowest joint over those frames (0 when none)
};

// Sums over motions; result() averages over all foot-frames / frames of every motion added.
class PlausibilityAccumulator {
 public:
  static constexpr double kFloatHeight = 0.02, kMaxFlightSeconds = 1.0;
  explicit PlausibilityAccumulator(double fps = 30, double contact_height = 0.05)
      : fps_(fps), contact_(contact_height) {}
  void add(const JointSeq& j);
  Plausibility result() const;
  int64_t motions() const { return motions_; }

 private:
  double fps_, contact_;
  int64_t motions_ = 0, foot_frames_ = 0, contact_steps_ = 0, frames_ = 0, jerk_frames_ = 0;
  double skate_sum_ = 0, pen_sum_ = 0, pen_max_ = 0, jerk_sum_ = 0, root_sum_ = 0, float_sum_ = 0;
  int64_t root_steps_ = 0, float_frames_ = 0;
};

}  // namespace teach::eval
