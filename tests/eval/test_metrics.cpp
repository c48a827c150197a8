// DEFINITIONS §7 metrics: golden values from the independent numpy implementation
// (tests/ref/eval_metrics_ref.py) on fixed random motions, and hand-checkable cases.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/eval/metrics.h"
#include "teach/formats/npy.h"
#include "test_util.h"

namespace {

using teach::eval::JointSeq;
using teach::eval::kJoints;

// A standing SMPL rest skeleton (Z up) turned by a yaw that changes over time, moved along a
// wandering trajectory, with per-joint wobble: a plausible random motion in the Y-up metric frame.
JointSeq random_motion(std::mt19937& rng, int64_t frames) {
  std::array<std::array<double, 3>, kJoints> rest{};
  for (int j = 0; j < kJoints; ++j) {
    const int p = teach::body::kParents[j];
    for (int c = 0; c < 3; ++c) rest[j][c] = (p < 0 ? 0.0 : rest[p][c]) + teach::body::kRestOffsets[j][c];
  }
  std::normal_distribution<double> n(0, 1);
  std::vector<double> zup(frames * kJoints * 3);
  double yaw = n(rng), yaw_rate = 0.05 * n(rng), x = n(rng), y = n(rng), h = 0.95 + 0.05 * n(rng);
  const double vx = 0.02 * n(rng), vy = 0.02 * n(rng);
  for (int64_t t = 0; t < frames; ++t) {
    yaw += yaw_rate + 0.01 * n(rng);
    x += vx + 0.003 * n(rng);
    y += vy + 0.003 * n(rng);
    const double c = std::cos(yaw), s = std::sin(yaw);
    for (int j = 0; j < kJoints; ++j) {
      const double rx = rest[j][0] + 0.01 * n(rng), ry = rest[j][1] + 0.01 * n(rng);
      double* p = &zup[(t * kJoints + j) * 3];
      p[0] = x + c * rx - s * ry;
      p[1] = y + s * rx + c * ry;
      p[2] = h + rest[j][2] + 0.01 * n(rng) + 0.05 * std::sin(0.2 * static_cast<double>(t) + j);
    }
  }
  return teach::eval::from_zup(zup.data(), frames);
}

void expect_near_rel(double got, double want, const std::string& what) {
  EXPECT_NEAR(got, want, 1e-9 * std::max(1.0, std::abs(want))) << what;
}

TEST(EvalMetrics, MatchesNumpyReference) {
  std::mt19937 rng(20221213);
  teach::formats::NpyMap npz;
  std::vector<JointSeq> gens, gts;
  std::vector<std::vector<int64_t>> bounds;
  for (int i = 0; i < 5; ++i) {
    const int64_t len0 = 30 + 7 * i, len1 = 35 + 3 * i;
    gens.push_back(random_motion(rng, len0 + len1));
    gts.push_back(random_motion(rng, len0 + len1 + (i % 2 ? 4 : 0)));  // longer ground truth: cut
    bounds.push_back({len0});
    const std::string k = std::to_string(i);
    npz["gen_" + k] = teach::formats::NpyArray::from_f8({gens[i].frames, kJoints, 3}, gens[i].xyz);
    npz["gt_" + k] = teach::formats::NpyArray::from_f8({gts[i].frames, kJoints, 3}, gts[i].xyz);
    npz["bounds_" + k] = teach::formats::NpyArray::from_i8({1}, bounds[i]);
  }
  teach::test::TempDir dir;
  teach::formats::write_npz(dir / "in.npz", npz, false);
  const auto ref =
      nlohmann::json::parse(teach::test::run_python("tests/ref/eval_metrics_ref.py", (dir / "in.npz").string()));

  teach::eval::ApeAveAccumulator acc;
  teach::eval::JerkAccumulator jerk;
  std::vector<double> trans;
  for (size_t i = 0; i < gens.size(); ++i) {
    acc.add(gens[i], gts[i]);
    const int64_t T = std::min(gens[i].frames, gts[i].frames);
    JointSeq g, r;
    g.frames = r.frames = T;
    g.xyz = teach::eval::canonicalize(gens[i].head(T)).global;
    r.xyz = teach::eval::canonicalize(gts[i].head(T)).global;
    jerk.add(g, r, bounds[i]);
    trans.push_back(teach::eval::transition_distance(gens[i], bounds[i][0]));
  }
  const auto m = acc.result();
  expect_near_rel(m.ape_root, ref["ape_root"], "ape_root");
  expect_near_rel(m.ape_traj, ref["ape_traj"], "ape_traj");
  expect_near_rel(m.ape_local, ref["ape_local"], "ape_local");
  expect_near_rel(m.ape_global, ref["ape_global"], "ape_global");
  expect_near_rel(m.ave_root, ref["ave_root"], "ave_root");
  expect_near_rel(m.ave_traj, ref["ave_traj"], "ave_traj");
  expect_near_rel(m.ave_local, ref["ave_local"], "ave_local");
  expect_near_rel(m.ave_global, ref["ave_global"], "ave_global");
  EXPECT_GT(m.ape_root, 0.01);  // random motions are far apart: the comparison is not of zeros
  ASSERT_EQ(trans.size(), ref["transitions"].size());
  for (size_t i = 0; i < trans.size(); ++i) expect_near_rel(trans[i], ref["transitions"][i], "transition");
  EXPECT_EQ(jerk.windows(), ref["windows"].get<int64_t>());
  expect_near_rel(jerk.peak_jerk(), ref["peak_jerk"], "peak_jerk");
  expect_near_rel(jerk.auj(), ref["auj"], "auj");

  const auto curve = teach::eval::jerk_curve(gens[0]);
  ASSERT_EQ(curve.size(), ref["jerk_0"].size());
  for (size_t t = 0; t < curve.size(); ++t) expect_near_rel(curve[t], ref["jerk_0"][t], "jerk_0");
  const auto c = teach::eval::canonicalize(gens[0]);
  for (const auto& [name, got] : {std::pair{"root", &c.root}, std::pair{"traj", &c.traj}, std::pair{"local", &c.local},
                                  std::pair{"global", &c.global}}) {
    const auto& want = ref["canon_0"][name];
    ASSERT_EQ(got->size(), want.size()) << name;
    for (size_t k = 0; k < got->size(); ++k) expect_near_rel((*got)[k], want[k], name);
  }
}

TEST(EvalMetrics, IdenticalMotionsGiveZero) {
  std::mt19937 rng(1);
  const auto a = random_motion(rng, 70);
  teach::eval::ApeAveAccumulator acc;
  acc.add(a, a);
  const auto m = acc.result();
  for (double v :
       {m.ape_root, m.ape_traj, m.ape_local, m.ape_global, m.ave_root, m.ave_traj, m.ave_local, m.ave_global})
    EXPECT_EQ(v, 0.0);
  teach::eval::JerkAccumulator jerk;
  jerk.add(a, a, {35});
  EXPECT_EQ(jerk.auj(), 0.0);
  EXPECT_GT(jerk.peak_jerk(), 0.0);
}

// The canonicalization removes where a motion starts and which way it faces: moving and
// turning a whole motion about the vertical changes no metric.
TEST(EvalMetrics, InvariantToPlacementAndHeading) {
  std::mt19937 rng(2);
  const auto a = random_motion(rng, 60);
  JointSeq b = a;
  const double c = std::cos(1.1), s = std::sin(1.1);
  for (int64_t t = 0; t < a.frames; ++t)
    for (int j = 0; j < kJoints; ++j) {
      const double x = a.at(t, j, 0), z = a.at(t, j, 2);
      b.at(t, j, 0) = c * x + s * z + 3.0;
      b.at(t, j, 1) = a.at(t, j, 1) + 0.4;  // the floor is found again
      b.at(t, j, 2) = -s * x + c * z - 2.0;
    }
  teach::eval::ApeAveAccumulator acc;
  acc.add(b, a);
  const auto m = acc.result();
  for (double v :
       {m.ape_root, m.ape_traj, m.ape_local, m.ape_global, m.ave_root, m.ave_traj, m.ave_local, m.ave_global})
    EXPECT_NEAR(v, 0.0, 1e-12);
}

// The root raised by h on every frame (feet, hence the floor, unchanged): APE_root = h, the
// root is 1 of 22 joints of mean global, local poses exclude the root; variances are unchanged.
TEST(EvalMetrics, ConstantRootOffsetGivesThatOffset) {
  std::mt19937 rng(3);
  const auto a = random_motion(rng, 80);
  JointSeq b = a;
  const double h = 0.07;
  for (int64_t t = 0; t < a.frames; ++t) b.at(t, 0, 1) += h;
  teach::eval::ApeAveAccumulator acc;
  acc.add(b, a);
  const auto m = acc.result();
  EXPECT_NEAR(m.ape_root, h, 1e-12);
  EXPECT_NEAR(m.ape_global, h / kJoints, 1e-12);
  EXPECT_NEAR(m.ape_traj, 0.0, 1e-12);
  EXPECT_NEAR(m.ape_local, 0.0, 1e-12);
  for (double v : {m.ave_root, m.ave_traj, m.ave_local, m.ave_global}) EXPECT_NEAR(v, 0.0, 1e-12);
}

// Two straight walks with the same pose at different speeds: the trajectory error grows by the
// speed difference per frame, by hand. Hips and shoulders are made left/right symmetric so that
// the heading is axis-aligned and the variances stay per-axis.
TEST(EvalMetrics, TrajectoryByHand) {
  std::array<std::array<double, 3>, kJoints> rest{};
  for (int j = 0; j < kJoints; ++j) {
    const int p = teach::body::kParents[j];
    for (int c = 0; c < 3; ++c) rest[j][c] = (p < 0 ? 0.0 : rest[p][c]) + teach::body::kRestOffsets[j][c];
  }
  for (auto [l, r] : {std::pair{1, 2}, std::pair{16, 17}}) rest[r][1] = rest[l][1];
  const int64_t T = 40;
  auto walk = [&](double speed) {
    std::vector<double> zup(T * kJoints * 3);
    for (int64_t t = 0; t < T; ++t)
      for (int j = 0; j < kJoints; ++j) {
        double* p = &zup[(t * kJoints + j) * 3];
        p[0] = rest[j][0] + speed * static_cast<double>(t);
        p[1] = rest[j][1];
        p[2] = rest[j][2] + 1.0;
      }
    return teach::eval::from_zup(zup.data(), T);
  };
  teach::eval::ApeAveAccumulator acc;
  acc.add(walk(0.02), walk(0.01));
  const auto m = acc.result();
  // |traj_gen(t) - traj_gt(t)| = 0.01 t, summed over t < T and divided by T.
  const double want = 0.01 * static_cast<double>(T - 1) / 2.0;
  EXPECT_NEAR(m.ape_traj, want, 1e-12);
  EXPECT_NEAR(m.ape_root, want, 1e-12);
  EXPECT_NEAR(m.ape_local, 0.0, 1e-12);
  EXPECT_NEAR(m.ape_global, want, 1e-12);  // every joint moves with the root
  // var of 0.02 t minus var of 0.01 t over t = 0..T-1: (0.02^2 - 0.01^2) T (T + 1) / 12.
  EXPECT_NEAR(m.ave_traj, (0.0004 - 0.0001) * T * (T + 1) / 12.0, 1e-12);
  EXPECT_NEAR(m.ave_local, 0.0, 1e-12);
}

TEST(EvalMetrics, TransitionDistanceAndJerkOfAStep) {
  std::vector<double> zup(60 * kJoints * 3, 0.0);
  for (int64_t t = 30; t < 60; ++t)
    for (int j = 0; j < kJoints; ++j) zup[(t * kJoints + j) * 3 + 0] = 0.3;  // a 0.3 m jump at frame 30
  for (int64_t t = 0; t < 60; ++t)
    for (int j = 0; j < kJoints; ++j) zup[(t * kJoints + j) * 3 + 2] = 0.05 * j;  // feet low, body up
  const auto a = teach::eval::from_zup(zup.data(), 60);
  EXPECT_NEAR(teach::eval::transition_distance(a, 30), 0.3, 1e-15);
  EXPECT_EQ(teach::eval::transition_distance(a, 20), 0.0);
  const auto curve = teach::eval::jerk_curve(a);
  ASSERT_EQ(curve.size(), 57u);
  // The third difference of a step is the second difference of a spike: 0.3 * (1, -2, 1).
  EXPECT_NEAR(curve[27], 0.3, 1e-15);
  EXPECT_NEAR(curve[28], 0.6, 1e-15);
  EXPECT_NEAR(curve[29], 0.3, 1e-15);
  EXPECT_NEAR(curve[26], 0.0, 1e-15);
  EXPECT_NEAR(curve[30], 0.0, 1e-15);
  teach::eval::JerkAccumulator jerk;
  jerk.add(a, a, {30, 5, 50});  // the windows of 5 and 50 do not fit
  EXPECT_EQ(jerk.windows(), 1);
  EXPECT_EQ(jerk.skipped(), 2);
  EXPECT_NEAR(jerk.peak_jerk(), 0.6, 1e-15);
}

TEST(EvalMetrics, SoftMinIsTheReleasedFormula) {
  EXPECT_NEAR(teach::eval::soft_min({1.0, 1.0, 1.0}, 0.5), 1.0 - std::log(1.5), 1e-15);
  EXPECT_NEAR(teach::eval::soft_min({0.0, 0.2}, 0.5), -std::log(0.5 + std::exp(-0.2)), 1e-15);
}

TEST(EvalMetrics, BadInputsAreErrors) {
  teach::eval::ApeAveAccumulator acc;
  EXPECT_THROW(acc.result(), teach::Error);
  JointSeq one;
  one.frames = 1;
  one.xyz.assign(kJoints * 3, 0.0);
  EXPECT_THROW(acc.add(one, one), teach::Error);
  EXPECT_THROW(teach::eval::transition_distance(one, 1), teach::Error);
  teach::eval::JerkAccumulator jerk;
  EXPECT_THROW(jerk.auj(), teach::Error);
}

}  // namespace
