// The paper's metrics (DEFINITIONS §7) on joint positions of the SMPL 22-joint skeleton: APE and AVE
// after the released "rifke" canonicalization, transition distance, and the FlowMDM jerk
// metrics (Peak Jerk, AUJ). Plain C++ (no torch): everything is a few loops over (T, 22, 3).
//
// Coordinates are Y up, metres (the released code's convention; `from_zup` converts the
// AMASS-world joints that teach's FK produces).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace teach::eval {

inline constexpr int kJoints = 22;

// Joint positions (T, 22, 3), row-major, Y up, metres.
struct JointSeq {
  int64_t frames = 0;
  std::vector<double> xyz;

  double& at(int64_t t, int j, int c) { return xyz[(t * kJoints + j) * 3 + c]; }
  double at(int64_t t, int j, int c) const { return xyz[(t * kJoints + j) * 3 + c]; }
  // The first `frames` frames.
  JointSeq head(int64_t frames) const;
};

// (x, y, z) Z up -> (x, z, -y) Y up, as body/skeleton.h's kZupToYup.
JointSeq from_zup(const double* joints_zup, int64_t frames);

// The released soft minimum: min(x) - log(softness + exp(min(x) - max(x))). It is not a
// bound on min(x): for a constant x it lies log(1 + softness) below it.
double soft_min(const std::vector<double>& x, double softness);

// DEFINITIONS §7 canonicalization of one sequence (the released Rifke transform and its inverse).
struct Canonical {
  int64_t frames = 0;
  std::vector<double> root;   // (T, 3): trajectory x, floored root height, trajectory z
  std::vector<double> traj;   // (T, 2): ground-plane root position, frame 0 at the origin, frame 0's heading
  std::vector<double> local;  // (T, 21, 3): non-root joints around the root's ground position, facing forward per frame
  std::vector<double> global;  // (T, 22, 3): all joints in frame 0's heading and position
};
Canonical canonicalize(const JointSeq& j);

struct ApeAve {
  double ape_root = 0, ape_traj = 0, ape_local = 0, ape_global = 0;
  double ave_root = 0, ave_traj = 0, ave_local = 0, ave_global = 0;
};

// Sums over sequences as the released ComputeMetrics: APE divides by the total number of
// frames, AVE by the number of sequences; local/global are then averaged over joints.
class ApeAveAccumulator {
 public:
  // Both are cut to the shorter length (at least 2 frames).
  void add(const JointSeq& generated, const JointSeq& ground_truth);
  ApeAve result() const;
  int64_t sequences() const { return sequences_; }
  int64_t frames() const { return frames_; }

 private:
  int64_t sequences_ = 0, frames_ = 0;
  double ape_root_ = 0, ape_traj_ = 0, ave_root_ = 0, ave_traj_ = 0;
  std::array<double, kJoints - 1> ape_local_{}, ave_local_{};
  std::array<double, kJoints> ape_global_{}, ave_global_{};
};

// Mean over joints of |J[len0] - J[len0 - 1]|: the step from action 0's last frame to action
// 1's first (paper Table 2).
double transition_distance(const JointSeq& j, int64_t len0);

// Per-frame jerk (FlowMDM): for t in [0, T-3), max over joints of sum over x, y, z of
// |p[t+3] - 3 p[t+2] + 3 p[t+1] - p[t]|, in metres per frame^3 (x 27000 for m/s^3 at 30 fps).
std::vector<double> jerk_curve(const JointSeq& j);

inline constexpr int kJerkWindow = 30;  // frames around each boundary: offsets -15 .. +14

// Peak Jerk and AUJ: the jerk curves of every boundary window [b-15, b+15) are averaged over
// boundaries (of all sequences); Peak Jerk is the maximum of the generated mean curve, AUJ the
// sum over the window of |generated - ground truth|.
class JerkAccumulator {
 public:
  // `boundaries`: first frame index of each action after the first. Windows that do not fit in
  // either curve are skipped (counted in skipped()).
  void add(const JointSeq& generated, const JointSeq& ground_truth, const std::vector<int64_t>& boundaries);
  std::array<double, kJerkWindow> mean_curve(bool generated) const;
  double peak_jerk(bool generated = true) const;
  double auj() const;
  int64_t windows() const { return windows_; }
  int64_t skipped() const { return skipped_; }

 private:
  std::array<double, kJerkWindow> sum_gen_{}, sum_gt_{};
  int64_t windows_ = 0, skipped_ = 0;
};

}  // namespace teach::eval
