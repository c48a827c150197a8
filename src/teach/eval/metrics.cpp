#include "teach/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "teach/core/error.h"

namespace teach::eval {
namespace {

// SMPL joint indices (body/skeleton.h) used by the canonicalization.
constexpr int kLeftHip = 1, kRightHip = 2, kLeftAnkle = 7, kRightAnkle = 8, kLeftFoot = 10, kRightFoot = 11;
constexpr int kLeftShoulder = 16, kRightShoulder = 17;
constexpr double kFloorSoftness = 0.5;

// Per-coordinate unbiased variance over time of a (T, dims) block with the given stride.
void variance(const std::vector<double>& x, int64_t frames, int dims, int stride, int offset, double* out) {
  for (int c = 0; c < dims; ++c) {
    double mean = 0;
    for (int64_t t = 0; t < frames; ++t) mean += x[t * stride + offset + c];
    mean /= static_cast<double>(frames);
    double s = 0;
    for (int64_t t = 0; t < frames; ++t) {
      const double d = x[t * stride + offset + c] - mean;
      s += d * d;
    }
    out[c] = s / static_cast<double>(frames - 1);
  }
}

double l2(const double* a, const double* b, int dims) {
  double s = 0;
  for (int c = 0; c < dims; ++c) s += (a[c] - b[c]) * (a[c] - b[c]);
  return std::sqrt(s);
}

// Sum over time of the L2 distance of (T, dims) blocks, and the L2 distance of their variances.
struct BlockError {
  double ape = 0, ave = 0;
};
BlockError block_error(const std::vector<double>& g, const std::vector<double>& r, int64_t frames, int dims, int stride,
                       int offset) {
  BlockError e;
  for (int64_t t = 0; t < frames; ++t) e.ape += l2(&g[t * stride + offset], &r[t * stride + offset], dims);
  double vg[3], vr[3];
  variance(g, frames, dims, stride, offset, vg);
  variance(r, frames, dims, stride, offset, vr);
  e.ave = l2(vg, vr, dims);
  return e;
}

}  // namespace

JointSeq JointSeq::head(int64_t n) const {
  if (n < 0 || n > frames) throw Error("JointSeq::head: " + std::to_string(n) + " frames of " + std::to_string(frames));
  JointSeq out;
  out.frames = n;
  out.xyz.assign(xyz.begin(), xyz.begin() + n * kJoints * 3);
  return out;
}

JointSeq from_zup(const double* p, int64_t frames) {
  JointSeq j;
  j.frames = frames;
  j.xyz.resize(frames * kJoints * 3);
  for (int64_t i = 0; i < frames * kJoints; ++i) {
    j.xyz[i * 3 + 0] = p[i * 3 + 0];
    j.xyz[i * 3 + 1] = p[i * 3 + 2];
    j.xyz[i * 3 + 2] = -p[i * 3 + 1];
  }
  return j;
}

double soft_min(const std::vector<double>& x, double softness) {
  if (x.empty()) throw Error("soft_min of an empty sequence");
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  return *lo - std::log(softness + std::exp(*lo - *hi));
}

Canonical canonicalize(const JointSeq& j) {
  const int64_t T = j.frames;
  if (T < 1 || static_cast<int64_t>(j.xyz.size()) != T * kJoints * 3)
    throw Error("canonicalize: expected (T, 22, 3) joints, got " + std::to_string(j.xyz.size()) + " numbers for " +
                std::to_string(T) + " frames");
  // 1. Floor: soft minimum over time of the lowest ankle/foot joint.
  std::vector<double> lowest(T);
  for (int64_t t = 0; t < T; ++t)
    lowest[t] =
        std::min({j.at(t, kLeftAnkle, 1), j.at(t, kRightAnkle, 1), j.at(t, kLeftFoot, 1), j.at(t, kRightFoot, 1)});
  const double floor = soft_min(lowest, kFloorSoftness);

  Canonical c;
  c.frames = T;
  c.root.resize(T * 3);
  c.traj.resize(T * 2);
  c.local.resize(T * (kJoints - 1) * 3);
  c.global.resize(T * kJoints * 3);
  std::vector<double> angle(T), vel_local(T * 2);
  for (int64_t t = 0; t < T; ++t) {
    const double tx = j.at(t, 0, 0), tz = j.at(t, 0, 2);
    // 3. Facing from the hips and shoulders; forward = normalize(-across_z, across_x) = (sin, cos).
    double ax = 0, az = 0;
    for (auto [r, l] : {std::pair{kRightHip, kLeftHip}, std::pair{kRightShoulder, kLeftShoulder}}) {
      ax += j.at(t, r, 0) - j.at(t, l, 0);
      az += j.at(t, r, 2) - j.at(t, l, 2);
    }
    const double n = std::hypot(az, ax);
    const double s = -az / n, co = ax / n;
    angle[t] = std::atan2(s, co);
    // Local poses: around the root's ground position, rotated by the inverse heading.
    for (int k = 1; k < kJoints; ++k) {
      const double x = j.at(t, k, 0) - tx, z = j.at(t, k, 2) - tz;
      double* out = &c.local[(t * (kJoints - 1) + (k - 1)) * 3];
      out[0] = x * co - z * s;
      out[1] = j.at(t, k, 1) - floor;
      out[2] = x * s + z * co;
    }
    const double vx = t == 0 ? 0.0 : tx - j.at(t - 1, 0, 0);
    const double vz = t == 0 ? 0.0 : tz - j.at(t - 1, 0, 2);
    vel_local[t * 2 + 0] = vx * co - vz * s;
    vel_local[t * 2 + 1] = vx * s + vz * co;
  }
  // 4. Rebuild relative to frame 0: rotate back by the heading change since frame 0 and
  // integrate the trajectory from the origin (the released code's inverse transform).
  double px = 0, pz = 0;
  for (int64_t t = 0; t < T; ++t) {
    const double a = angle[t] - angle[0];
    const double ca = std::cos(a), sa = std::sin(a);
    px += vel_local[t * 2 + 0] * ca + vel_local[t * 2 + 1] * sa;
    pz += -vel_local[t * 2 + 0] * sa + vel_local[t * 2 + 1] * ca;
    const double root_y = j.at(t, 0, 1) - floor;
    c.traj[t * 2 + 0] = px;
    c.traj[t * 2 + 1] = pz;
    c.root[t * 3 + 0] = px;
    c.root[t * 3 + 1] = root_y;
    c.root[t * 3 + 2] = pz;
    double* g = &c.global[t * kJoints * 3];
    g[0] = px, g[1] = root_y, g[2] = pz;
    for (int k = 1; k < kJoints; ++k) {
      const double* l = &c.local[(t * (kJoints - 1) + (k - 1)) * 3];
      g[k * 3 + 0] = l[0] * ca + l[2] * sa + px;
      g[k * 3 + 1] = l[1];
      g[k * 3 + 2] = -l[0] * sa + l[2] * ca + pz;
    }
  }
  return c;
}

void ApeAveAccumulator::add(const JointSeq& generated, const JointSeq& ground_truth) {
  const int64_t T = std::min(generated.frames, ground_truth.frames);
  if (T < 2) throw Error("APE/AVE need motions of at least 2 frames, got " + std::to_string(T));
  const Canonical g = canonicalize(generated.head(T)), r = canonicalize(ground_truth.head(T));
  ++sequences_;
  frames_ += T;
  auto root = block_error(g.root, r.root, T, 3, 3, 0);
  auto traj = block_error(g.traj, r.traj, T, 2, 2, 0);
  ape_root_ += root.ape, ave_root_ += root.ave;
  ape_traj_ += traj.ape, ave_traj_ += traj.ave;
  for (int k = 0; k < kJoints - 1; ++k) {
    auto e = block_error(g.local, r.local, T, 3, (kJoints - 1) * 3, k * 3);
    ape_local_[k] += e.ape, ave_local_[k] += e.ave;
  }
  for (int k = 0; k < kJoints; ++k) {
    auto e = block_error(g.global, r.global, T, 3, kJoints * 3, k * 3);
    ape_global_[k] += e.ape, ave_global_[k] += e.ave;
  }
}

ApeAve ApeAveAccumulator::result() const {
  if (sequences_ == 0) throw Error("no sequences were evaluated");
  const double nf = static_cast<double>(frames_), ns = static_cast<double>(sequences_);
  auto mean = [](const auto& a) {
    double s = 0;
    for (double v : a) s += v;
    return s / static_cast<double>(a.size());
  };
  ApeAve m;
  m.ape_root = ape_root_ / nf;
  m.ape_traj = ape_traj_ / nf;
  m.ape_local = mean(ape_local_) / nf;
  m.ape_global = mean(ape_global_) / nf;
  m.ave_root = ave_root_ / ns;
  m.ave_traj = ave_traj_ / ns;
  m.ave_local = mean(ave_local_) / ns;
  m.ave_global = mean(ave_global_) / ns;
  return m;
}

double transition_distance(const JointSeq& j, int64_t len0) {
  if (len0 < 1 || len0 >= j.frames)
    throw Error("transition at frame " + std::to_string(len0) + " outside a " + std::to_string(j.frames) +
                "-frame motion");
  double s = 0;
  for (int k = 0; k < kJoints; ++k) {
    double d[3];
    for (int c = 0; c < 3; ++c) d[c] = j.at(len0, k, c) - j.at(len0 - 1, k, c);
    s += std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  }
  return s / kJoints;
}

std::vector<double> jerk_curve(const JointSeq& j) {
  std::vector<double> out;
  for (int64_t t = 0; t + 3 < j.frames; ++t) {
    double worst = 0;
    for (int k = 0; k < kJoints; ++k) {
      double s = 0;
      for (int c = 0; c < 3; ++c)
        s += std::abs(j.at(t + 3, k, c) - 3 * j.at(t + 2, k, c) + 3 * j.at(t + 1, k, c) - j.at(t, k, c));
      worst = std::max(worst, s);
    }
    out.push_back(worst);
  }
  return out;
}

void JerkAccumulator::add(const JointSeq& generated, const JointSeq& ground_truth,
                          const std::vector<int64_t>& boundaries) {
  const auto g = jerk_curve(generated), r = jerk_curve(ground_truth);
  const int64_t n = static_cast<int64_t>(std::min(g.size(), r.size()));
  for (int64_t b : boundaries) {
    const int64_t lo = b - kJerkWindow / 2;
    if (lo < 0 || lo + kJerkWindow > n) {
      ++skipped_;
      continue;
    }
    for (int i = 0; i < kJerkWindow; ++i) {
      sum_gen_[i] += g[lo + i];
      sum_gt_[i] += r[lo + i];
    }
    ++windows_;
  }
}

std::array<double, kJerkWindow> JerkAccumulator::mean_curve(bool generated) const {
  if (windows_ == 0) throw Error("no 30-frame window around a boundary fits in the evaluated motions");
  std::array<double, kJerkWindow> out{};
  for (int i = 0; i < kJerkWindow; ++i) out[i] = (generated ? sum_gen_[i] : sum_gt_[i]) / static_cast<double>(windows_);
  return out;
}

double JerkAccumulator::peak_jerk(bool generated) const {
  const auto c = mean_curve(generated);
  return *std::max_element(c.begin(), c.end());
}

double JerkAccumulator::auj() const {
  const auto g = mean_curve(true), r = mean_curve(false);
  double s = 0;
  for (int i = 0; i < kJerkWindow; ++i) s += std::abs(g[i] - r[i]);
  return s;
}

}  // namespace teach::eval
