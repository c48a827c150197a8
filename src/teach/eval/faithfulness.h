// Text faithfulness by nearest neighbour: a generated motion counts as faithful when the real
// window closest to it in a pose-feature space carries the text it was generated from.
//
// Pose features of a window (after the DEFINITIONS §7 canonicalization, so placement and heading do
// not matter): the mean and standard deviation over time of each non-root joint's local
// position (21 x 3 x 2), of the root height (2), and the mean horizontal root speed (1):
// 129 numbers. Distances are Euclidean after z-scoring every dimension with the statistics
// of the reference windows.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "teach/eval/metrics.h"

namespace teach::eval {

inline constexpr int kPoseFeatureDim = 129;

std::vector<double> pose_features(const JointSeq& j, double fps = 30);

// How much a window moves: the mean over non-root joints and axes of the standard deviation
// over time of the local position (m). A motion regressed to its text's mean moves less than
// any of the text's real windows, which this shows.
double motion_amplitude(const std::vector<double>& pose_features);

// The standard error of a top-1 rate with the texts, not the samples, as the unit: a model draws
// much the same motion for a text every time, so its samples of one text are not independent
// draws. `per_text` holds each text's share of correct samples; the sample standard deviation
// over the texts divided by the square root of their count (0 for fewer than two texts).
double standard_error_over_texts(const std::vector<double>& per_text);

// Start frames of windows of `len` frames every `stride` frames inside [begin, end); one
// window of the whole range when it is shorter than `len` but at least `min_len`.
std::vector<std::pair<int64_t, int64_t>> windows_in(int64_t begin, int64_t end, int64_t len, int64_t stride,
                                                    int64_t min_len);

class NearestNeighbour {
 public:
  void add(std::vector<double> features, std::string label);
  // Computes the z-scoring statistics; call after the last add().
  void fit();
  std::string classify(const std::vector<double>& features) const;
  std::set<std::string> labels() const;
  size_t size() const { return labels_.size(); }

 private:
  std::vector<std::vector<double>> feats_;
  std::vector<std::string> labels_;
  std::vector<double> mean_, inv_std_;
};

}  // namespace teach::eval
