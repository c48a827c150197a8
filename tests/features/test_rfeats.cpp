// The 135-D rfeats and their normalization, on teach::body::Motion and frames x 135 double
// buffers. The old LibTorch version also ran the round trip on float32 tensors and normalized
// float32 features; the library is double only now, so those run in double.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include "arrays.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/core/mat3.h"
#include "teach/features/normalization.h"
#include "teach/features/rfeats.h"
#include "teach/geometry/rotation.h"
#include "test_util.h"

using namespace teach::features;
using teach::ActionFrame;
using teach::Facing;
using teach::Mat3;
using teach::Vec3;
using teach::body::kNumJoints;
using teach::geometry::axis_angle_to_matrix;
using teach::test::flat;
constexpr double kPi = std::numbers::pi;

namespace {

// A random AMASS-like motion: standing body (Rx(pi/2)) with a random heading, random local
// joint rotations, a wandering root.
Motion random_motion(int64_t T, uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> normal;
  Motion m;
  for (int64_t i = 0; i < T * kNumJoints; ++i)
    m.rots.push_back(axis_angle_to_matrix({0.4 * normal(gen), 0.4 * normal(gen), 0.4 * normal(gen)}));
  const double heading = std::uniform_real_distribution<double>(0.0, 1.0)(gen) * 6.0 - 3.0;
  const Mat3 stand = axis_angle_to_matrix({kPi / 2, 0.0, 0.0});
  const Mat3 turn = teach::geometry::rotation_z(heading);
  Vec3 walk;
  for (int64_t t = 0; t < T; ++t) {
    m.rots[size_t(t * kNumJoints)] = turn * stand * m.rots[size_t(t * kNumJoints)];
    walk = walk + Vec3{normal(gen), normal(gen), normal(gen)};  // cumsum of Gaussian steps
    m.trans.push_back(0.05 * walk + Vec3{0.0, 0.0, 0.9});
  }
  return m;
}

Motion identity_motion(int64_t T) {
  Motion m;
  m.rots.assign(size_t(T * kNumJoints), Mat3::identity());
  m.trans.assign(size_t(T), Vec3{});
  return m;
}

// Joints 1..21 of every frame, and the root of every frame, as flat doubles.
std::vector<double> local_joints(const Motion& m) {
  std::vector<Mat3> r;
  for (int64_t t = 0; t < m.frames(); ++t)
    for (int j = 1; j < kNumJoints; ++j) r.push_back(m.rots[size_t(t * kNumJoints + j)]);
  return flat(r);
}
std::vector<double> column(std::span<const double> f, int d) {
  std::vector<double> c;
  for (size_t i = size_t(d); i < f.size(); i += kFeatureDim) c.push_back(f[i]);
  return c;
}

}  // namespace

TEST(Rfeats, HandBuiltMotion) {
  // Frame 0 root is a pure turn Rz(0.3): its axis-angle z is 0.3, so the canonical turn is
  // Rz(0.3 + pi/2) and the canonical root of frame 0 is Rz(-pi/2), rows (0,1,0), (-1,0,0).
  const int T = 3;
  Motion m = identity_motion(T);
  for (int t = 0; t < T; ++t) m.rots[size_t(t * kNumJoints)] = teach::geometry::rotation_z(0.3 + 0.1 * t);
  m.trans = {{1.0, 2.0, 0.9}, {1.1, 2.0, 0.95}, {1.1, 2.2, 0.95}};
  auto f = motion_to_features(m);
  ASSERT_EQ(f.size(), size_t(T * kFeatureDim));
  auto F = [&](int t, int k) { return f[size_t(t * kFeatureDim + k)]; };
  // Heights.
  EXPECT_DOUBLE_EQ(F(0, 0), 0.9);
  EXPECT_DOUBLE_EQ(F(2, 0), 0.95);
  // Velocities: 0, then (0.1, 0) and (0, 0.2) turned by Rz(-(0.3 + pi/2)).
  const double s = std::sin(0.3), c = std::cos(0.3);
  EXPECT_EQ(F(0, 1), 0.0);
  EXPECT_EQ(F(0, 2), 0.0);
  EXPECT_NEAR(F(1, 1), -0.1 * s, 1e-15);
  EXPECT_NEAR(F(1, 2), -0.1 * c, 1e-15);
  EXPECT_NEAR(F(2, 1), 0.2 * c, 1e-15);
  EXPECT_NEAR(F(2, 2), -0.2 * s, 1e-15);
  // Root rot6d of frame 0: (0, 1, 0, -1, 0, 0); of frame 1: Rz(0.1 - pi/2).
  const double r0[6] = {0, 1, 0, -1, 0, 0};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(F(0, 3 + k), r0[k], 1e-15) << k;
  const double a = 0.1 - kPi / 2;
  const double r1[6] = {std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(F(1, 3 + k), r1[k], 1e-15) << k;
  // Identity joints: rows (1,0,0), (0,1,0).
  const double id[6] = {1, 0, 0, 0, 1, 0};
  for (int j = 1; j < 22; ++j)
    for (int k = 0; k < 6; ++k) EXPECT_EQ(F(2, 3 + 6 * j + k), id[k]);
  // Without canonicalization the raw root and velocity are kept.
  auto raw = motion_to_features(m, false);
  EXPECT_NEAR(raw[size_t(1 * kFeatureDim + 1)], 0.1, 1e-15);
  EXPECT_NEAR(raw[3], c, 1e-15);
}

TEST(Rfeats, InverseOfForwardIsTheCanonicalMotion) {
  // (Formerly run for float64 and float32 tensors; double only now, same tolerances.)
  auto m = random_motion(60, 7);
  auto back = features_to_motion(motion_to_features(m));
  auto canon = canonicalize(m);
  ASSERT_EQ(back.frames(), m.frames());
  ASSERT_EQ(canon.frames(), m.frames());
  EXPECT_ALL_NEAR(flat(back.rots), flat(canon.rots), 1e-5);
  EXPECT_ALL_NEAR(flat(back.trans), flat(canon.trans), 1e-5);
  // Only the root turned: local joints are untouched.
  EXPECT_ALL_NEAR(local_joints(canon), local_joints(m), 0.0);
  // Heights untouched; ground-plane distances preserved (a rotation).
  std::vector<double> h_canon, h_orig, d_canon, d_orig;
  for (int64_t t = 0; t < m.frames(); ++t) {
    h_canon.push_back(canon.trans[t].z);
    h_orig.push_back(m.trans[t].z);
    d_canon.push_back(std::hypot(canon.trans[t].x - canon.trans[0].x, canon.trans[t].y - canon.trans[0].y));
    d_orig.push_back(std::hypot(m.trans[t].x - m.trans[0].x, m.trans[t].y - m.trans[0].y));
  }
  EXPECT_ALL_NEAR(h_canon, h_orig, 0.0);
  EXPECT_ALL_NEAR(d_canon, d_orig, 1e-5);
  // In double the round trip is much tighter than the float-era tolerance.
  EXPECT_ALL_NEAR(flat(back.rots), flat(canon.rots), 1e-12);
  EXPECT_ALL_NEAR(flat(back.trans), flat(canon.trans), 1e-12);
}

TEST(Rfeats, CanonicalHeadingIsUnchanged) {
  // A first root whose axis-angle z is -pi/2 gives the canonical turn Rz(0) = I.
  auto m = random_motion(20, 3);
  m.rots[0] = axis_angle_to_matrix({0.3, -0.2, -kPi / 2});
  const Vec3 origin = m.trans[0];
  for (auto& p : m.trans) p = p - Vec3{origin.x, origin.y, 0.0};
  EXPECT_ALL_NEAR(canonical_turn(m).m, Mat3::identity().m, 1e-12);
  auto c = canonicalize(m);
  EXPECT_ALL_NEAR(flat(c.rots), flat(m.rots), 1e-12);
  EXPECT_ALL_NEAR(flat(c.trans), flat(m.trans), 1e-12);
  EXPECT_ALL_NEAR(motion_to_features(m), motion_to_features(m, false), 1e-12);
  // Canonicalizing twice changes nothing more (the turn of a canonical motion is I).
  auto cc = canonicalize(c);
  EXPECT_ALL_NEAR(flat(cc.rots), flat(c.rots), 1e-12);
}

TEST(Rfeats, TravelFrameTurnsTheFirstActionsTravelOntoMinusX) {
  // A body facing +y that walks off at 30 degrees for 1 s (30 frames, 1 m), then turns back
  // along -x for the second action: the travel frame puts the first action's displacement on
  // -x, whatever the facing; the heading frame turns by the facing only.
  const int T = 60, first = 30;
  Motion m = identity_motion(T);
  const double a = kPi / 6;
  for (int t = 0; t < T; ++t) {
    m.rots[size_t(t * kNumJoints)] = axis_angle_to_matrix({0.0, 0.0, 1.2});
    const double s = std::min(t, first) / 30.0, back = std::max(0, t - first) / 30.0;
    m.trans[size_t(t)] = {3.0 + s * std::cos(a) - back, -1.0 + s * std::sin(a), 0.9};
  }
  const Mat3 R = travel_turn(m, first);
  EXPECT_ALL_NEAR(R.m, teach::geometry::rotation_z(a + kPi).m, 1e-12);
  const auto f = motion_to_features(m, Facing::travel, first);
  for (int t = 1; t < first; ++t) {
    EXPECT_NEAR(f[size_t(t * kFeatureDim + 1)], -1.0 / 30.0, 1e-12) << t;
    EXPECT_NEAR(f[size_t(t * kFeatureDim + 2)], 0.0, 1e-12) << t;
  }
  // The root orientation turns with it: the same turn on every frame, and the inverse
  // transform gives the canonicalized motion.
  const Motion c = canonicalize(m, R), back = features_to_motion(f);
  EXPECT_ALL_NEAR(flat(back.rots), flat(c.rots), 1e-12);
  EXPECT_ALL_NEAR(flat(back.trans), flat(c.trans), 1e-12);
  EXPECT_ALL_NEAR(c.rots[0].m, (R.transpose() * m.rots[0]).m, 1e-12);
  // The heading frame ignores the travel.
  EXPECT_ALL_NEAR(motion_to_features(m, Facing::heading, first), motion_to_features(m), 1e-12);
  // Under 0.1 m/s of net travel over the first action it is the heading frame: standing
  // still, and a step back and forth.
  Motion still = m;
  for (int t = 0; t < T; ++t) still.trans[size_t(t)] = {3.0 + 0.01 * std::sin(t), -1.0, 0.9};
  EXPECT_ALL_NEAR(travel_turn(still, first).m, canonical_turn(still).m, 1e-12);
  EXPECT_ALL_NEAR(motion_to_features(still, Facing::travel, first), motion_to_features(still), 1e-12);
  // Only the first 2 s count: a first action that walks +x for 2 s and then -x for longer
  // still travels +x.
  Motion longer = identity_motion(150);
  for (int t = 0; t < 150; ++t) longer.trans[size_t(t)] = {t < 60 ? t / 30.0 : 2.0 - (t - 60) / 30.0, 0.0, 0.9};
  EXPECT_ALL_NEAR(travel_turn(longer, 150).m, teach::geometry::rotation_z(kPi).m, 1e-12);
  // A one-frame action has no travel.
  EXPECT_ALL_NEAR(travel_turn(m, 1).m, canonical_turn(m).m, 1e-12);
}

TEST(Rfeats, TurnedFeaturesAreTheFeaturesOfTheTurnedFrame) {
  // turn_features on features in one frame gives the features in the frame turned by the angle:
  // every number, on a random body (local joints, height and frame 0's zero velocity unchanged).
  const Motion m = random_motion(40, 7);
  for (const double a : {0.3, -2.0, kPi}) {
    for (const double d : {0.0, 1.1, -0.4}) {
      auto f = motion_to_features(canonicalize(m, teach::geometry::rotation_z(a)), false);
      turn_features(f, d);
      EXPECT_ALL_NEAR(f, motion_to_features(canonicalize(m, teach::geometry::rotation_z(a + d)), false), 1e-12);
    }
  }
  std::vector<double> bad(kFeatureDim + 1);
  EXPECT_THROW(turn_features(bad, 1.0), teach::Error);
}

TEST(Rfeats, TravelAngleOfASecondAction) {
  // Frames 0..29 walk +x; frames 30..89 walk +y at 1 m/s: the second action's travel angle puts
  // +y on -x (pi/2 + pi); the first's puts +x there (pi), as travel_turn does.
  Motion m = identity_motion(90);
  const Mat3 facing = axis_angle_to_matrix({0.0, 0.0, 0.7});
  for (int t = 0; t < 90; ++t) {
    m.rots[size_t(t * kNumJoints)] = facing;
    m.trans[size_t(t)] = t < 30 ? Vec3{t / 30.0, 0.0, 0.9} : Vec3{29 / 30.0, (t - 29) / 30.0, 0.9};
  }
  EXPECT_NEAR(travel_angle(m, 0, 30), kPi, 1e-12);
  EXPECT_ALL_NEAR(travel_turn(m, 30).m, teach::geometry::rotation_z(kPi).m, 1e-12);
  EXPECT_NEAR(travel_angle(m, 30, 90), kPi / 2 + kPi, 1e-12);
  EXPECT_NEAR(facing_angle(m, Facing::travel, 30), kPi, 1e-12);
  EXPECT_NEAR(facing_angle(m, Facing::heading, 30), 0.7 + kPi / 2, 1e-12);
  // A second action that stands: the released heading of the frame before it (frame 29).
  Motion stand = m;
  for (int t = 30; t < 90; ++t) stand.trans[size_t(t)] = stand.trans[29];
  stand.rots[size_t(29 * kNumJoints)] = axis_angle_to_matrix({0.0, 0.0, -0.5});
  EXPECT_NEAR(travel_angle(stand, 30, 90), -0.5 + kPi / 2, 1e-12);
  EXPECT_THROW(travel_angle(m, 30, 30), teach::Error);
  EXPECT_THROW(travel_angle(m, 0, 91), teach::Error);
}

TEST(Rfeats, NextActionAngleIsWhereTheActionEndsTravelling) {
  // Features of a walk that goes +x for 1 s, then +y for the last 0.5 s: the next action's frame
  // puts +y on -x. Standing still at the end: the last frame's released heading.
  Motion m = identity_motion(45);
  for (int t = 0; t < 45; ++t) {
    m.rots[size_t(t * kNumJoints)] = axis_angle_to_matrix({0.0, 0.0, 0.25});
    m.trans[size_t(t)] = t < 30 ? Vec3{t / 30.0, 0.0, 0.9} : Vec3{29 / 30.0, (t - 29) / 30.0, 0.9};
  }
  const auto f = motion_to_features(m, false);
  EXPECT_NEAR(next_action_angle(f), kPi / 2 + kPi, 1e-9);
  Motion still = m;
  for (int t = 30; t < 45; ++t) still.trans[size_t(t)] = still.trans[29];
  EXPECT_NEAR(next_action_angle(motion_to_features(still, false)), 0.25 + kPi / 2, 1e-9);
  EXPECT_THROW(next_action_angle(std::vector<double>{}), teach::Error);
}

TEST(Rfeats, VelocityIntegration) {
  // A root walking a circle: velocities integrate back to the path (from its first point).
  const int T = 90;
  std::vector<std::array<double, 2>> xy(T);
  for (int t = 0; t < T; ++t) xy[size_t(t)] = {2.0 * std::cos(t / 30.0), 2.0 * std::sin(t / 30.0)};
  // The forward transform's velocity (no canonicalization): 0, then xy[t] - xy[t-1].
  Motion walk = identity_motion(T);
  for (int t = 0; t < T; ++t) walk.trans[size_t(t)] = {xy[size_t(t)][0], xy[size_t(t)][1], 0.8};
  auto fw = motion_to_features(walk, false);
  EXPECT_EQ(fw[1], 0.0);
  EXPECT_EQ(fw[2], 0.0);
  EXPECT_EQ(fw[size_t(5 * kFeatureDim + 1)], xy[5][0] - xy[4][0]);
  EXPECT_EQ(fw[size_t(5 * kFeatureDim + 2)], xy[5][1] - xy[4][1]);
  // Features written by hand: height 0.8, those velocities, identity rot6d everywhere.
  std::vector<double> f(size_t(T * kFeatureDim), 0.0);
  const double id6[6] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0};
  for (int t = 0; t < T; ++t) {
    double* row = &f[size_t(t * kFeatureDim)];
    row[0] = 0.8;
    if (t > 0) row[1] = xy[size_t(t)][0] - xy[size_t(t - 1)][0], row[2] = xy[size_t(t)][1] - xy[size_t(t - 1)][1];
    for (int j = 0; j < kNumJoints; ++j)
      for (int k = 0; k < 6; ++k) row[3 + 6 * j + k] = id6[k];
  }
  EXPECT_ALL_NEAR(fw, f, 0.0);
  auto m = features_to_motion(f);
  ASSERT_EQ(m.frames(), T);
  std::vector<double> got_xy, want_xy, got_z;
  for (int t = 0; t < T; ++t) {
    got_xy.insert(got_xy.end(), {m.trans[size_t(t)].x, m.trans[size_t(t)].y});
    want_xy.insert(want_xy.end(), {xy[size_t(t)][0] - xy[0][0], xy[size_t(t)][1] - xy[0][1]});
    got_z.push_back(m.trans[size_t(t)].z);
  }
  EXPECT_ALL_NEAR(got_xy, want_xy, 1e-12);
  EXPECT_ALL_NEAR(got_z, std::vector<double>(T, 0.8), 0.0);
  EXPECT_ALL_NEAR(flat(m.rots), flat(identity_motion(T).rots), 0.0);
}

TEST(Rfeats, FramesAreIndependentOfTheClipAround) {
  // What the batched test checked (clip i of a batch equals the clip alone), for the
  // frames x 135 layout: a clip's features depend only on its own frames.
  auto m = random_motion(30, 11);
  const int64_t k = 12, n = 10;
  auto part = m.slice(k, n);
  ASSERT_EQ(part.frames(), n);
  // Without canonicalization a slice's rows are the full clip's rows, except the first
  // velocity, which restarts at 0.
  auto full = motion_to_features(m, false), sub = motion_to_features(part, false);
  ASSERT_EQ(sub.size(), size_t(n * kFeatureDim));
  for (int64_t t = 0; t < n; ++t)
    for (int d = 0; d < kFeatureDim; ++d) {
      const double want = (t == 0 && (d == 1 || d == 2)) ? 0.0 : full[size_t((k + t) * kFeatureDim + d)];
      EXPECT_EQ(sub[size_t(t * kFeatureDim + d)], want) << t << " " << d;
    }
  // With canonicalization the slice gets its own turn: heights and local joints are the same.
  auto fc = motion_to_features(m), sc = motion_to_features(part);
  const auto heights = column(fc, 0);
  EXPECT_ALL_NEAR(column(sc, 0), std::vector<double>(heights.begin() + k, heights.begin() + k + n), 0.0);
  for (int64_t t = 0; t < n; ++t)
    for (int d = 9; d < kFeatureDim; ++d)
      EXPECT_EQ(sc[size_t(t * kFeatureDim + d)], fc[size_t((k + t) * kFeatureDim + d)]) << t << " " << d;
  // And the inverse of a frame range of features is the full inverse restarted at that frame.
  auto fk = std::span<const double>(fc).subspan(size_t(k * kFeatureDim), size_t(n * kFeatureDim));
  auto back_full = features_to_motion(fc), back_part = features_to_motion(fk);
  ASSERT_EQ(back_part.frames(), n);
  std::vector<double> want;
  for (int64_t t = 0; t < n; ++t) {
    const Vec3 p = back_full.trans[size_t(k + t)], o = back_full.trans[size_t(k)];
    want.insert(want.end(), {p.x - o.x, p.y - o.y, p.z});
  }
  EXPECT_ALL_NEAR(flat(back_part.trans), want, 1e-14);
  EXPECT_ALL_NEAR(flat(back_part.rots), flat(back_full.slice(k, n).rots), 0.0);
  // Two clips' features laid end to end (as a batch buffer): each clip's range decodes like
  // the clip alone.
  auto a = random_motion(30, 21), b = random_motion(30, 22);
  auto fa = motion_to_features(a), fb = motion_to_features(b);
  std::vector<double> both = fa;
  both.insert(both.end(), fb.begin(), fb.end());
  auto second = features_to_motion(std::span<const double>(both).subspan(fa.size()));
  EXPECT_ALL_NEAR(flat(second.trans), flat(features_to_motion(fb).trans), 1e-14);
  EXPECT_ALL_NEAR(flat(second.rots), flat(features_to_motion(fb).rots), 1e-14);
  EXPECT_ALL_NEAR(flat(second.trans), flat(canonicalize(b).trans), 1e-12);
}

TEST(Rfeats, RejectsBadShapes) {
  Motion m21;
  m21.rots.assign(4 * 21, Mat3::identity());
  m21.trans.assign(4, Vec3{});
  EXPECT_THROW(motion_to_features(m21), teach::Error);
  Motion mismatched = identity_motion(4);
  mismatched.trans.push_back({});
  EXPECT_THROW(motion_to_features(mismatched), teach::Error);
  EXPECT_THROW(motion_to_features(Motion{}), teach::Error);  // no frames
  EXPECT_THROW(canonical_turn(Motion{}), teach::Error);
  EXPECT_THROW(canonicalize(m21), teach::Error);
  EXPECT_THROW(features_to_motion(std::vector<double>(4 * 134)), teach::Error);
  EXPECT_THROW(features_to_motion(std::vector<double>{}), teach::Error);
  EXPECT_THROW(m21.slice(3, 2), teach::Error);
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
  ASSERT_TRUE(norm.defined());
  ASSERT_EQ(norm.mean().size(), 135u);
  ASSERT_EQ(norm.std().size(), 135u);
  EXPECT_NEAR(norm.mean()[0], 0.860602975, 1e-12);
  EXPECT_NEAR(norm.std()[0], 0.154639065, 1e-12);
  EXPECT_NEAR(norm.mean()[134], 0.00372018921, 1e-14);
  // The canonical root: R[0][2] and R[1][0] near -1 on average (rows of Rz(-pi/2) Rx(pi/2)).
  EXPECT_LT(norm.mean()[5], -0.7);
  EXPECT_LT(norm.mean()[6], -0.7);
  // (Formerly float32 features; double now, same tolerances.)
  std::mt19937_64 gen(9);
  std::normal_distribution<double> normal;
  std::vector<double> f(10 * kFeatureDim);
  for (auto& v : f) v = normal(gen);
  auto n = f;
  norm.normalize(n);
  EXPECT_NEAR(n[0], (f[0] - 0.860602975) / 0.154639065, 1e-5);
  // Every dimension of every frame: (f - mean) / (std + 1e-12).
  for (size_t i = 0; i < f.size(); ++i)
    EXPECT_DOUBLE_EQ(n[i], (f[i] - norm.mean()[i % 135]) / (norm.std()[i % 135] + 1e-12)) << i;
  auto back = n;
  norm.unnormalize(back);
  EXPECT_ALL_NEAR(back, f, 1e-5);
  EXPECT_ALL_NEAR(back, f, 1e-12);
}

TEST(Normalizer, ComputeSaveLoad) {
  std::vector<std::vector<double>> clips = {motion_to_features(random_motion(40, 1)),
                                            motion_to_features(random_motion(25, 2))};
  auto norm = Normalizer::compute(clips);
  std::vector<double> all = clips[0];
  all.insert(all.end(), clips[1].begin(), clips[1].end());
  const size_t N = all.size() / kFeatureDim;
  std::vector<double> mean(kFeatureDim, 0.0), sd(kFeatureDim, 0.0);
  for (size_t i = 0; i < all.size(); ++i) mean[i % kFeatureDim] += all[i] / double(N);
  EXPECT_ALL_NEAR(norm.mean(), mean, 1e-14);
  // Unbiased std, checked against the definition.
  for (size_t i = 0; i < all.size(); ++i) sd[i % kFeatureDim] += std::pow(all[i] - mean[i % kFeatureDim], 2);
  for (auto& v : sd) v = std::sqrt(v / double(N - 1));
  EXPECT_ALL_NEAR(norm.std(), sd, 1e-14);
  // The clips are pooled frame by frame: one concatenated clip gives the same statistics.
  auto pooled = Normalizer::compute({all});
  EXPECT_ALL_NEAR(pooled.mean(), norm.mean(), 1e-14);
  EXPECT_ALL_NEAR(pooled.std(), norm.std(), 1e-14);
  auto n = all;
  norm.normalize(n);
  // Dimensions with spread come out zero-mean, unit-std.
  auto h = column(n, 0);
  double m0 = 0, v0 = 0;
  for (double v : h) m0 += v / double(h.size());
  for (double v : h) v0 += (v - m0) * (v - m0) / double(h.size() - 1);
  EXPECT_NEAR(m0, 0.0, 1e-12);
  EXPECT_NEAR(std::sqrt(v0), 1.0, 1e-9);

  teach::test::TempDir dir;
  norm.save_tsv(dir / "stats.tsv", "test stats");
  auto back = Normalizer::load_tsv(dir / "stats.tsv");
  EXPECT_ALL_NEAR(back.mean(), norm.mean(), 0.0);
  EXPECT_ALL_NEAR(back.std(), norm.std(), 0.0);
}

TEST(Normalizer, RejectsBadShapes) {
  // The frames x 135 layout: buffers that are not whole frames, and statistics of the wrong
  // size, are refused.
  auto norm = Normalizer::load_tsv(teach::test::shared_path("data/stats/teach_babel-amass_rfeats_mean_std.tsv"));
  std::vector<double> bad(134);
  EXPECT_THROW(norm.normalize(bad), teach::Error);
  EXPECT_THROW(norm.unnormalize(bad), teach::Error);
  std::vector<double> none;
  EXPECT_NO_THROW(norm.normalize(none));  // zero frames
  std::vector<double> one(135);
  EXPECT_THROW(Normalizer().normalize(one), teach::Error);  // no statistics
  EXPECT_THROW(Normalizer(std::vector<double>(134), std::vector<double>(135)), teach::Error);
  EXPECT_THROW(Normalizer(std::vector<double>(135), std::vector<double>(135, -1.0)), teach::Error);
  EXPECT_THROW(Normalizer::compute({}), teach::Error);
  EXPECT_THROW(Normalizer::compute({std::vector<double>(136)}), teach::Error);
  EXPECT_THROW(Normalizer::compute({std::vector<double>(135)}), teach::Error);  // one frame: no std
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
  std::string good =
      teach::test::read_text(teach::test::shared_path("data/stats/teach_babel-amass_rfeats_mean_std.tsv"));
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
