#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <numbers>

#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/features/normalization.h"
#include "teach/features/rfeats.h"
#include "teach/geometry/rotation.h"
#include "tensor_util.h"
#include "test_util.h"

using namespace teach::features;
using teach::geometry::axis_angle_to_matrix;
constexpr double kPi = std::numbers::pi;

namespace {

// A random AMASS-like motion: standing body (Rx(pi/2)) with a random heading, random local
// joint rotations, a wandering root.
Motion random_motion(int64_t T, at::ScalarType dtype, uint64_t seed) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  auto aa = torch::randn({T, 22, 3}, gen, torch::kFloat64) * 0.4;
  auto rots = axis_angle_to_matrix(aa);
  const double heading = torch::rand({1}, gen, torch::kFloat64).item<double>() * 6.0 - 3.0;
  auto stand = axis_angle_to_matrix(torch::tensor({kPi / 2, 0.0, 0.0}, torch::kFloat64));
  auto turn = teach::geometry::rotation_z(torch::tensor(heading, torch::kFloat64));
  rots.select(1, 0).copy_(torch::matmul(torch::matmul(turn, stand), rots.select(1, 0)));
  auto trans = torch::randn({T, 3}, gen, torch::kFloat64).cumsum(0) * 0.05;
  trans.select(1, 2).add_(0.9);
  return {rots.to(dtype), trans.to(dtype)};
}

}  // namespace

TEST(Rfeats, HandBuiltMotion) {
  // Frame 0 root is a pure turn Rz(0.3): its axis-angle z is 0.3, so the canonical turn is
  // Rz(0.3 + pi/2) and the canonical root of frame 0 is Rz(-pi/2), rows (0,1,0), (-1,0,0).
  const int T = 3;
  auto rots = torch::eye(3, torch::kFloat64).expand({T, 22, 3, 3}).clone();
  for (int t = 0; t < T; ++t)
    rots[t][0] = teach::geometry::rotation_z(torch::tensor(0.3 + 0.1 * t, torch::kFloat64));
  auto trans = torch::tensor({1.0, 2.0, 0.9, 1.1, 2.0, 0.95, 1.1, 2.2, 0.95}, torch::kFloat64).reshape({T, 3});
  auto f = motion_to_features({rots, trans});
  ASSERT_EQ(f.sizes(), (std::vector<int64_t>{T, kFeatureDim}));
  auto F = f.accessor<double, 2>();
  // Heights.
  EXPECT_DOUBLE_EQ(F[0][0], 0.9);
  EXPECT_DOUBLE_EQ(F[2][0], 0.95);
  // Velocities: 0, then (0.1, 0) and (0, 0.2) turned by Rz(-(0.3 + pi/2)).
  const double s = std::sin(0.3), c = std::cos(0.3);
  EXPECT_EQ(F[0][1], 0.0);
  EXPECT_EQ(F[0][2], 0.0);
  EXPECT_NEAR(F[1][1], -0.1 * s, 1e-15);
  EXPECT_NEAR(F[1][2], -0.1 * c, 1e-15);
  EXPECT_NEAR(F[2][1], 0.2 * c, 1e-15);
  EXPECT_NEAR(F[2][2], -0.2 * s, 1e-15);
  // Root rot6d of frame 0: (0, 1, 0, -1, 0, 0); of frame 1: Rz(0.1 - pi/2).
  const double r0[6] = {0, 1, 0, -1, 0, 0};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(F[0][3 + k], r0[k], 1e-15) << k;
  const double a = 0.1 - kPi / 2;
  const double r1[6] = {std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(F[1][3 + k], r1[k], 1e-15) << k;
  // Identity joints: rows (1,0,0), (0,1,0).
  const double id[6] = {1, 0, 0, 0, 1, 0};
  for (int j = 1; j < 22; ++j)
    for (int k = 0; k < 6; ++k) EXPECT_EQ(F[2][3 + 6 * j + k], id[k]);
  // Without canonicalization the raw root and velocity are kept.
  auto raw = motion_to_features({rots, trans}, false);
  EXPECT_NEAR(raw[1][1].item<double>(), 0.1, 1e-15);
  EXPECT_NEAR(raw[0][3].item<double>(), c, 1e-15);
}

TEST(Rfeats, InverseOfForwardIsTheCanonicalMotion) {
  for (auto dtype : {torch::kFloat64, torch::kFloat32}) {
    auto m = random_motion(60, dtype, 7);
    auto back = features_to_motion(motion_to_features(m));
    auto canon = canonicalize(m);
    EXPECT_TENSOR_NEAR(back.rots, canon.rots, 1e-5);
    EXPECT_TENSOR_NEAR(back.trans, canon.trans, 1e-5);
    // Only the root turned: local joints are untouched.
    EXPECT_TENSOR_NEAR(canon.rots.narrow(1, 1, 21), m.rots.narrow(1, 1, 21), 0.0);
    // Heights untouched; ground-plane distances preserved (a rotation).
    EXPECT_TENSOR_NEAR(canon.trans.select(1, 2), m.trans.select(1, 2), 0.0);
    auto d_canon = (canon.trans.narrow(1, 0, 2) - canon.trans.narrow(1, 0, 2)[0]).norm(2, -1);
    auto d_orig = (m.trans.narrow(1, 0, 2) - m.trans.narrow(1, 0, 2)[0]).norm(2, -1);
    EXPECT_TENSOR_NEAR(d_canon, d_orig, 1e-5);
  }
}

TEST(Rfeats, CanonicalHeadingIsUnchanged) {
  // A first root whose axis-angle z is -pi/2 gives the canonical turn Rz(0) = I.
  auto m = random_motion(20, torch::kFloat64, 3);
  m.rots[0][0] = axis_angle_to_matrix(torch::tensor({0.3, -0.2, -kPi / 2}, torch::kFloat64));
  m.trans = m.trans - m.trans[0] * torch::tensor({1.0, 1.0, 0.0}, torch::kFloat64);
  EXPECT_TENSOR_NEAR(canonical_turn(m), torch::eye(3, torch::kFloat64), 1e-12);
  auto c = canonicalize(m);
  EXPECT_TENSOR_NEAR(c.rots, m.rots, 1e-12);
  EXPECT_TENSOR_NEAR(c.trans, m.trans, 1e-12);
  EXPECT_TENSOR_NEAR(motion_to_features(m), motion_to_features(m, false), 1e-12);
  // Canonicalizing twice changes nothing more (the turn of a canonical motion is I).
  auto cc = canonicalize(c);
  EXPECT_TENSOR_NEAR(cc.rots, c.rots, 1e-12);
}

TEST(Rfeats, VelocityIntegration) {
  // A root walking a circle: velocities integrate back to the path (from its first point).
  const int T = 90;
  auto t = torch::arange(T, torch::kFloat64) / 30.0;
  auto xy = torch::stack({torch::cos(t), torch::sin(t)}, -1) * 2.0;
  auto vel = trajectory_velocity(xy);
  EXPECT_TENSOR_NEAR(vel[0], torch::zeros({2}, torch::kFloat64), 0.0);
  EXPECT_TENSOR_NEAR(vel[5], xy[5] - xy[4], 0.0);
  auto f = torch::zeros({T, kFeatureDim}, torch::kFloat64);
  f.narrow(1, 1, 2).copy_(vel);
  f.narrow(1, 3, 132).copy_(torch::tensor({1.0, 0.0, 0.0, 0.0, 1.0, 0.0}, torch::kFloat64).repeat({22}));
  f.select(1, 0).fill_(0.8);
  auto m = features_to_motion(f);
  EXPECT_TENSOR_NEAR(m.trans.narrow(1, 0, 2), xy - xy[0], 1e-12);
  EXPECT_TENSOR_NEAR(m.trans.select(1, 2), torch::full({T}, 0.8, torch::kFloat64), 0.0);
  EXPECT_TENSOR_NEAR(m.rots, torch::eye(3, torch::kFloat64).expand({T, 22, 3, 3}), 0.0);
}

TEST(Rfeats, BatchedEqualsPerClip) {
  auto a = random_motion(30, torch::kFloat64, 11), b = random_motion(30, torch::kFloat64, 12);
  Motion batch{torch::stack({a.rots, b.rots}), torch::stack({a.trans, b.trans})};
  auto f = motion_to_features(batch);
  EXPECT_TENSOR_NEAR(f[0], motion_to_features(a), 1e-14);
  EXPECT_TENSOR_NEAR(f[1], motion_to_features(b), 1e-14);
  auto back = features_to_motion(f);
  EXPECT_TENSOR_NEAR(back.trans[1], features_to_motion(f[1]).trans, 1e-14);
}

TEST(Rfeats, RejectsBadShapes) {
  EXPECT_THROW(motion_to_features({torch::zeros({4, 21, 3, 3}), torch::zeros({4, 3})}), teach::Error);
  EXPECT_THROW(motion_to_features({torch::zeros({4, 22, 3, 3}), torch::zeros({5, 3})}), teach::Error);
  EXPECT_THROW(features_to_motion(torch::zeros({4, 134})), teach::Error);
}

TEST(Rfeats, FeatureNames) {
  const auto& n = feature_names();
  ASSERT_EQ(n.size(), 135u);
  EXPECT_EQ(n[0], "root_height(transl_z)");
  EXPECT_EQ(n[3], "pelvis(global_orient).R[0][0]");
  EXPECT_EQ(n[134], "right_wrist.R[1][2]");
}

TEST(Normalizer, LoadsReleasedBabelStatistics) {
  auto norm = Normalizer::load_tsv(teach::test::shared_path("data/stats/teach_babel-amass_rfeats_mean_std.tsv"));
  EXPECT_NEAR(norm.mean()[0].item<double>(), 0.860602975, 1e-12);
  EXPECT_NEAR(norm.std()[0].item<double>(), 0.154639065, 1e-12);
  EXPECT_NEAR(norm.mean()[134].item<double>(), 0.00372018921, 1e-14);
  // The canonical root: R[0][2] and R[1][0] near -1 on average (rows of Rz(-pi/2) Rx(pi/2)).
  EXPECT_LT(norm.mean()[5].item<double>(), -0.7);
  EXPECT_LT(norm.mean()[6].item<double>(), -0.7);
  auto f = torch::randn({10, kFeatureDim}, torch::kFloat32);
  auto n = norm.normalize(f);
  EXPECT_EQ(n.scalar_type(), torch::kFloat32);
  EXPECT_NEAR(n[0][0].item<float>(), (f[0][0].item<float>() - 0.860602975f) / 0.154639065f, 1e-5);
  EXPECT_TENSOR_NEAR(norm.unnormalize(n), f, 1e-5);
}

TEST(Normalizer, ComputeSaveLoad) {
  std::vector<at::Tensor> clips = {motion_to_features(random_motion(40, torch::kFloat64, 1)),
                                   motion_to_features(random_motion(25, torch::kFloat64, 2))};
  auto norm = Normalizer::compute(clips);
  auto all = torch::cat(clips);
  EXPECT_TENSOR_NEAR(norm.mean(), all.mean(0), 1e-14);
  // Unbiased std, checked against the definition.
  auto var = ((all - all.mean(0)).pow(2)).sum(0) / (all.size(0) - 1);
  EXPECT_TENSOR_NEAR(norm.std(), var.sqrt(), 1e-14);
  auto n = norm.normalize(all);
  // Dimensions with spread come out zero-mean, unit-std.
  EXPECT_NEAR(n.select(1, 0).mean().item<double>(), 0.0, 1e-12);
  EXPECT_NEAR(n.select(1, 0).std().item<double>(), 1.0, 1e-9);

  teach::test::TempDir dir;
  norm.save_tsv(dir / "stats.tsv", "test stats");
  auto back = Normalizer::load_tsv(dir / "stats.tsv");
  EXPECT_TENSOR_NEAR(back.mean(), norm.mean(), 0.0);
  EXPECT_TENSOR_NEAR(back.std(), norm.std(), 0.0);
}

TEST(Normalizer, RejectsBadFiles) {
  teach::test::TempDir dir;
  auto expect_error = [&](const std::string& text, const std::string& needle) {
    teach::test::write_text(dir / "bad.tsv", text);
    try {
      Normalizer::load_tsv(dir / "bad.tsv");
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const teach::Error& e) {
      std::string msg = e.what();
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    }
  };
  std::string good = teach::test::read_text(teach::test::shared_path("data/stats/teach_babel-amass_rfeats_mean_std.tsv"));
  expect_error("", "no header");
  expect_error("idx\tname\tmean\n", "header");
  expect_error(good.substr(0, good.size() / 2), "");  // truncated mid-row or mid-file
  std::string nan = good;
  nan.replace(nan.find("0.860602975"), 11, "nan");
  expect_error(nan, "not a finite number");
  std::string renamed = good;
  renamed.replace(renamed.find("root_height(transl_z)"), 21, "root_height");
  expect_error(renamed, "should be 'root_height(transl_z)'");
  expect_error(good + "135\textra\t0\t1\n", "more than 135 rows");
  EXPECT_THROW(Normalizer::load_tsv(dir / "missing.tsv"), teach::Error);
}
