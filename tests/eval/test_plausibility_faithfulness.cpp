// Foot skating / penetration / mean jerk by hand, and the nearest-neighbour text-faithfulness
// classifier's pieces (pose features, windows, classification).
#include <gtest/gtest.h>

#include <cmath>

#include "teach/core/error.h"
#include "teach/eval/faithfulness.h"
#include "teach/eval/plausibility.h"

namespace {

using teach::eval::JointSeq;
using teach::eval::kJoints;

// Every joint at height 1 m except the feet (joints 10, 11), placed by `foot(t, j)`.
JointSeq body(int64_t frames) {
  JointSeq j;
  j.frames = frames;
  j.xyz.assign(frames * kJoints * 3, 0.0);
  for (int64_t t = 0; t < frames; ++t)
    for (int k = 0; k < kJoints; ++k) j.at(t, k, 1) = 1.0;
  return j;
}

TEST(Plausibility, SlidingFootOnTheFloor) {
  JointSeq j = body(31);
  for (int64_t t = 0; t < 31; ++t) {
    j.at(t, 10, 0) = 0.5 * static_cast<double>(t) / 30.0;  // slides at 0.5 m/s at 2 cm
    j.at(t, 10, 1) = 0.02;
    j.at(t, 11, 1) = 0.20;  // the other foot is lifted: never in contact
  }
  teach::eval::PlausibilityAccumulator acc;
  acc.add(j);
  const auto p = acc.result();
  EXPECT_NEAR(p.skating, 0.5, 1e-12);
  EXPECT_NEAR(p.contact_fraction, 0.5, 1e-12);
  EXPECT_EQ(p.penetration, 0.0);
  EXPECT_NEAR(p.mean_jerk, 0.0, 1e-12);  // constant velocity
  EXPECT_EQ(p.root_speed, 0.0);          // the pelvis stays
}

TEST(Plausibility, PenetrationDepth) {
  JointSeq j = body(4);
  for (int64_t t = 0; t < 4; ++t) j.at(t, 11, 1) = t % 2 ? -0.03 : 0.01;  // below the floor on odd frames
  teach::eval::PlausibilityAccumulator acc;
  acc.add(j);
  const auto p = acc.result();
  EXPECT_NEAR(p.penetration, 0.015, 1e-12);
  EXPECT_NEAR(p.penetration_max, 0.03, 1e-12);
  EXPECT_EQ(p.skating, 0.0);  // the foot does not move horizontally
  EXPECT_GT(p.mean_jerk, 0.0);
}

TEST(Plausibility, BadInputs) {
  teach::eval::PlausibilityAccumulator acc;
  EXPECT_THROW(acc.result(), teach::Error);
  EXPECT_THROW(acc.add(body(1)), teach::Error);
}

// A standing figure (hips and shoulders give it a heading) that moves its arms by `amp`.
JointSeq figure(int64_t frames, double amp, double yaw, double dx) {
  JointSeq j = body(frames);
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (int64_t t = 0; t < frames; ++t)
    for (int k = 0; k < kJoints; ++k) {
      double x = 0.02 * k - 0.2, z = 0.0, y = 0.05 * k;
      if (k == 1 || k == 16) x = 0.15;   // left hip / shoulder
      if (k == 2 || k == 17) x = -0.15;  // right
      if (k >= 18) z = amp * std::sin(0.3 * static_cast<double>(t) + k);
      j.at(t, k, 0) = c * x + s * z + dx + 0.01 * static_cast<double>(t);
      j.at(t, k, 1) = y;
      j.at(t, k, 2) = -s * x + c * z;
    }
  return j;
}

TEST(Faithfulness, PoseFeaturesIgnorePlacementAndHeading) {
  const auto a = teach::eval::pose_features(figure(40, 0.2, 0.0, 0.0));
  const auto b = teach::eval::pose_features(figure(40, 0.2, 1.3, 5.0));
  ASSERT_EQ(a.size(), static_cast<size_t>(teach::eval::kPoseFeatureDim));
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-9) << i;
  EXPECT_NEAR(a.back(), 0.3, 1e-9);  // 1 cm per frame at 30 fps
}

TEST(Faithfulness, NearestNeighbourPicksTheCloserMotion) {
  teach::eval::NearestNeighbour nn;
  for (int i = 0; i < 3; ++i) {
    nn.add(teach::eval::pose_features(figure(40, 0.02 + 0.005 * i, 0.1 * i, i)), "stand");
    nn.add(teach::eval::pose_features(figure(40, 0.4 + 0.05 * i, -0.2 * i, -i)), "wave");
  }
  EXPECT_THROW(nn.classify(teach::eval::pose_features(figure(40, 0.0, 0, 0))), teach::Error);  // not fitted
  nn.fit();
  EXPECT_EQ(nn.size(), 6u);
  EXPECT_EQ(nn.labels().size(), 2u);
  EXPECT_EQ(nn.classify(teach::eval::pose_features(figure(40, 0.03, 2.0, 7.0))), "stand");
  EXPECT_EQ(nn.classify(teach::eval::pose_features(figure(40, 0.45, -1.0, 3.0))), "wave");
  EXPECT_THROW(nn.add({1.0, 2.0}, "short"), teach::Error);
}

TEST(Faithfulness, MotionAmplitudeIsTheMeanStdOfTheLocalPositions) {
  std::vector<double> f(teach::eval::kPoseFeatureDim, 0.5);  // means, root height, speed: not counted
  for (int k = 0; k < 63; ++k) f[2 * k + 1] = 0.0;
  f[1] = 0.06, f[3] = 0.03, f[125] = 0.09;  // the std of joint 1's x and y, of joint 21's z
  EXPECT_NEAR(teach::eval::motion_amplitude(f), 0.18 / 63, 1e-12);
  // Four arm joints swing along one axis by 0.2 sin(.) (std 0.2 / sqrt 2 over ~3 periods), the
  // other 59 of 63 joint axes stand still; twice the swing, twice the amplitude; none, none.
  const double a = teach::eval::motion_amplitude(teach::eval::pose_features(figure(60, 0.2, 0.4, 0.0)));
  const double b = teach::eval::motion_amplitude(teach::eval::pose_features(figure(60, 0.4, 0.4, 0.0)));
  EXPECT_NEAR(a, 4 * 0.2 / std::sqrt(2.0) / 63, 2e-4);
  EXPECT_NEAR(b, 2 * a, 1e-9);
  EXPECT_NEAR(teach::eval::motion_amplitude(teach::eval::pose_features(figure(60, 0.0, 0.4, 0.0))), 0.0, 1e-12);
  EXPECT_THROW(teach::eval::motion_amplitude({1.0}), teach::Error);
}

TEST(Faithfulness, StandardErrorTakesTheTextsAsTheUnit) {
  using teach::eval::standard_error_over_texts;
  // One text of four always right: mean 1/4, sample variance (9/16 + 3/16) / 3 = 1/4, over 4 texts.
  EXPECT_NEAR(standard_error_over_texts({1, 0, 0, 0}), std::sqrt(0.25 / 4), 1e-12);
  EXPECT_NEAR(standard_error_over_texts({1, 0}), 0.5, 1e-12);
  // The same rate for every text: no spread between texts, whatever the rate.
  EXPECT_NEAR(standard_error_over_texts({0.4, 0.4, 0.4}), 0.0, 1e-12);
  EXPECT_EQ(standard_error_over_texts({0.6}), 0.0);
  EXPECT_EQ(standard_error_over_texts({}), 0.0);
}

TEST(Faithfulness, Windows) {
  using W = std::vector<std::pair<int64_t, int64_t>>;
  EXPECT_EQ(teach::eval::windows_in(10, 100, 60, 30, 30), (W{{10, 70}, {40, 100}}));
  EXPECT_EQ(teach::eval::windows_in(10, 99, 60, 30, 30), (W{{10, 70}}));
  EXPECT_EQ(teach::eval::windows_in(0, 120, 60, 30, 30), (W{{0, 60}, {30, 90}, {60, 120}}));
  EXPECT_EQ(teach::eval::windows_in(0, 45, 60, 30, 30), (W{{0, 45}}));
  EXPECT_TRUE(teach::eval::windows_in(0, 20, 60, 30, 30).empty());
}

}  // namespace
