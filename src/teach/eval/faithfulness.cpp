#include "teach/eval/faithfulness.h"

#include <cmath>
#include <limits>

#include "teach/core/error.h"

namespace teach::eval {

std::vector<double> pose_features(const JointSeq& j, double fps) {
  if (j.frames < 2) throw Error("pose features need at least 2 frames, got " + std::to_string(j.frames));
  const Canonical c = canonicalize(j);
  const int64_t T = c.frames;
  std::vector<double> f;
  f.reserve(kPoseFeatureDim);
  auto mean_std = [&](auto value) {  // two passes: a near-constant joint must give ~0, not rounding noise
    double m = 0, v = 0;
    for (int64_t t = 0; t < T; ++t) m += value(t);
    m /= static_cast<double>(T);
    for (int64_t t = 0; t < T; ++t) v += (value(t) - m) * (value(t) - m);
    f.push_back(m);
    f.push_back(std::sqrt(v / static_cast<double>(T)));
  };
  for (int k = 0; k < kJoints - 1; ++k)
    for (int d = 0; d < 3; ++d) mean_std([&](int64_t t) { return c.local[(t * (kJoints - 1) + k) * 3 + d]; });
  mean_std([&](int64_t t) { return c.root[t * 3 + 1]; });
  double path = 0;
  for (int64_t t = 1; t < T; ++t)
    path += std::hypot(c.traj[t * 2] - c.traj[(t - 1) * 2], c.traj[t * 2 + 1] - c.traj[(t - 1) * 2 + 1]);
  f.push_back(path * fps / static_cast<double>(T - 1));
  return f;
}

double motion_amplitude(const std::vector<double>& f) {
  if (f.size() != static_cast<size_t>(kPoseFeatureDim))
    throw Error("motion amplitude: expected " + std::to_string(kPoseFeatureDim) + " features, got " +
                std::to_string(f.size()));
  constexpr int kLocal = (kJoints - 1) * 3;  // the (mean, std) pairs of the local positions come first
  double a = 0;
  for (int k = 0; k < kLocal; ++k) a += f[2 * k + 1];
  return a / kLocal;
}

double standard_error_over_texts(const std::vector<double>& per_text) {
  const auto n = static_cast<double>(per_text.size());
  if (per_text.size() < 2) return 0;
  double m = 0, v = 0;
  for (double x : per_text) m += x;
  m /= n;
  for (double x : per_text) v += (x - m) * (x - m);
  return std::sqrt(v / (n - 1) / n);
}

std::vector<std::pair<int64_t, int64_t>> windows_in(int64_t begin, int64_t end, int64_t len, int64_t stride,
                                                    int64_t min_len) {
  std::vector<std::pair<int64_t, int64_t>> out;
  if (end - begin < len) {
    if (end - begin >= min_len) out.emplace_back(begin, end);
    return out;
  }
  for (int64_t s = begin; s + len <= end; s += stride) out.emplace_back(s, s + len);
  return out;
}

void NearestNeighbour::add(std::vector<double> features, std::string label) {
  if (features.size() != static_cast<size_t>(kPoseFeatureDim))
    throw Error("nearest neighbour: expected " + std::to_string(kPoseFeatureDim) + " features, got " +
                std::to_string(features.size()));
  feats_.push_back(std::move(features));
  labels_.push_back(std::move(label));
}

void NearestNeighbour::fit() {
  if (feats_.empty()) throw Error("nearest neighbour: no reference windows");
  mean_.assign(kPoseFeatureDim, 0.0);
  inv_std_.assign(kPoseFeatureDim, 0.0);
  const double n = static_cast<double>(feats_.size());
  for (const auto& f : feats_)
    for (int d = 0; d < kPoseFeatureDim; ++d) mean_[d] += f[d] / n;
  for (int d = 0; d < kPoseFeatureDim; ++d) {
    double v = 0;
    for (const auto& f : feats_) v += (f[d] - mean_[d]) * (f[d] - mean_[d]) / n;
    inv_std_[d] = v > 1e-12 ? 1.0 / std::sqrt(v) : 0.0;  // a constant dimension tells nothing
  }
}

std::string NearestNeighbour::classify(const std::vector<double>& q) const {
  if (mean_.empty()) throw Error("nearest neighbour: fit() was not called");
  double best = std::numeric_limits<double>::infinity();
  size_t arg = 0;
  for (size_t i = 0; i < feats_.size(); ++i) {
    double d = 0;
    for (int k = 0; k < kPoseFeatureDim; ++k) {
      const double x = (q[k] - feats_[i][k]) * inv_std_[k];
      d += x * x;
    }
    if (d < best) best = d, arg = i;
  }
  return labels_[arg];
}

std::set<std::string> NearestNeighbour::labels() const { return {labels_.begin(), labels_.end()}; }

}  // namespace teach::eval
