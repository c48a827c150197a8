// Quaternion slerp of the transition smoothing (DEFINITIONS §6.2), on single quaternions in double
// precision (the old LibTorch version also built float32 weights; the library is double only).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "arrays.h"
#include "teach/core/error.h"
#include "teach/geometry/rotation.h"
#include "teach/geometry/slerp.h"
#include "test_util.h"

using namespace teach::geometry;
using teach::Vec3;
using teach::test::json_array;

namespace {

std::array<double, 4> arr(const Quat& q) { return {q.w, q.x, q.y, q.z}; }
Quat quat_at(const teach::test::Array& a, size_t i) { return {a[i * 4], a[i * 4 + 1], a[i * 4 + 2], a[i * 4 + 3]}; }
Quat neg(const Quat& q) { return {-q.w, -q.x, -q.y, -q.z}; }
Quat conj(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }
double qdot(const Quat& a, const Quat& b) { return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z; }
double qnorm(const Quat& q) { return std::sqrt(qdot(q, q)); }
// The rotation angle (in [0, pi]) that takes a to b.
double angle_between(const Quat& a, const Quat& b) {
  const Quat r = quaternion_multiply(conj(a), b);
  return 2.0 * std::atan2(std::sqrt(r.x * r.x + r.y * r.y + r.z * r.z), std::abs(r.w));
}

}  // namespace

TEST(Slerp, MatchesNumpyReference) {
  auto ref = nlohmann::json::parse(teach::test::run_python("tests/ref/geometry_ref.py"));
  auto q0 = json_array(ref["slerp_q0"]), q1 = json_array(ref["slerp_q1"]), t = json_array(ref["slerp_t"]);
  auto expected = json_array(ref["slerp"]);
  ASSERT_EQ(q0.shape, (std::vector<int64_t>{16, 4}));
  ASSERT_EQ(q1.shape, q0.shape);
  ASSERT_EQ(t.size(), 16u);
  std::vector<double> got;
  for (size_t i = 0; i < t.size(); ++i) {
    auto q = arr(slerp(quat_at(q0, i), quat_at(q1, i), t[i]));
    got.insert(got.end(), q.begin(), q.end());
  }
  EXPECT_ALL_NEAR(got, expected.v, 1e-12);
}

TEST(Slerp, EndpointsAndHalfway) {
  auto q0 = axis_angle_to_quaternion({0.0, 0.0, 0.0});
  auto q1 = axis_angle_to_quaternion({0.0, 0.0, std::numbers::pi / 2});
  EXPECT_ALL_NEAR(arr(slerp(q0, q1, 0.0)), arr(q0), 1e-15);
  EXPECT_ALL_NEAR(arr(slerp(q0, q1, 1.0)), arr(q1), 1e-15);
  // Halfway between 0 and 90 degrees about Z is 45 degrees: constant angular speed.
  auto half = axis_angle_to_quaternion({0.0, 0.0, std::numbers::pi / 4});
  EXPECT_ALL_NEAR(arr(slerp(q0, q1, 0.5)), arr(half), 1e-15);
  auto third = quaternion_to_axis_angle(slerp(q0, q1, 1.0 / 3));
  EXPECT_NEAR(third.z, std::numbers::pi / 6, 1e-14);
}

TEST(Slerp, TakesTheShortArc) {
  // -q1 is the same rotation; slerp towards it must not go the long way round.
  auto q0 = axis_angle_to_quaternion({0.0, 0.0, 0.2});
  auto q1 = axis_angle_to_quaternion({0.0, 0.0, 1.0});
  auto a = slerp(q0, q1, 0.5);
  auto b = slerp(q0, neg(q1), 0.5);
  EXPECT_ALL_NEAR(quaternion_to_matrix(a).m, quaternion_to_matrix(b).m, 1e-14);
  EXPECT_NEAR(quaternion_to_axis_angle(b).z, 0.6, 1e-14);
}

TEST(Slerp, LerpBelowThreshold) {
  // 1 - dot < 0.01 switches to the normalized lerp: check on both sides of the threshold.
  const Quat q0{1.0, 0.0, 0.0, 0.0};
  const double t = 0.3;
  for (double dot : {0.995, 0.985}) {
    const Quat q1{dot, std::sqrt(1 - dot * dot), 0.0, 0.0};
    auto got = slerp(q0, q1, t);
    std::array<double, 4> expected;
    if (1 - dot < 0.01) {
      for (int k = 0; k < 4; ++k) expected[size_t(k)] = (1 - t) * arr(q0)[size_t(k)] + t * arr(q1)[size_t(k)];
      double n = 0;
      for (double v : expected) n += v * v;
      for (double& v : expected) v /= std::sqrt(n);
    } else {
      const double om = std::acos(dot);
      for (int k = 0; k < 4; ++k)
        expected[size_t(k)] = std::sin((1 - t) * om) / std::sin(om) * arr(q0)[size_t(k)] +
                              std::sin(t * om) / std::sin(om) * arr(q1)[size_t(k)];
    }
    SCOPED_TRACE(dot);
    EXPECT_ALL_NEAR(arr(got), expected, 1e-15);
  }
  // Identical inputs stay put (no division by sin 0).
  auto same = slerp(q0, q0, 0.7);
  EXPECT_ALL_NEAR(arr(same), arr(q0), 1e-15);
}

TEST(Slerp, NormalizesItsInputs) {
  // Both ends are normalized first: scaled quaternions interpolate like the unit ones.
  auto q0 = axis_angle_to_quaternion({0.4, -0.1, 0.3});
  auto q1 = axis_angle_to_quaternion({-1.0, 0.7, 0.2});
  for (double t : {0.0, 0.25, 0.8, 1.0}) {
    const Quat a{2.5 * q0.w, 2.5 * q0.x, 2.5 * q0.y, 2.5 * q0.z}, b{0.3 * q1.w, 0.3 * q1.x, 0.3 * q1.y, 0.3 * q1.z};
    SCOPED_TRACE(t);
    auto got = slerp(a, b, t);
    EXPECT_ALL_NEAR(arr(got), arr(slerp(q0, q1, t)), 1e-15);
    EXPECT_NEAR(qnorm(got), 1.0, 1e-15) << t;
  }
}

TEST(Slerp, Weights) {
  auto w = slerp_weights(8);
  ASSERT_EQ(w.size(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(w[size_t(i)], (i + 1) / 9.0, 1e-15);
  EXPECT_EQ(slerp_weights(0).size(), 0u);
  EXPECT_EQ(slerp_weights(1), std::vector<double>{0.5});
  EXPECT_THROW(slerp_weights(-1), teach::Error);
}

TEST(Slerp, GapFramesOverJoints) {
  // What the batched (W, 22, 4) call did: every gap frame i and joint j takes weight w[i].
  // Per joint, the W frames advance at constant angular speed along the shorter arc.
  std::mt19937_64 gen(42);
  std::normal_distribution<double> normal;
  const int W = 8;
  const auto w = slerp_weights(W);
  int slerp_branch = 0;
  for (int j = 0; j < 22; ++j) {
    auto q0 = axis_angle_to_quaternion({normal(gen), normal(gen), normal(gen)});
    auto q1 = axis_angle_to_quaternion({normal(gen), normal(gen), normal(gen)});
    const double total = angle_between(q0, q1);
    const bool lerp = 1 - std::abs(qdot(q0, q1)) < 0.01;
    slerp_branch += !lerp;
    double prev = 0;
    for (int i = 0; i < W; ++i) {
      auto q = slerp(q0, q1, w[size_t(i)]);
      EXPECT_NEAR(qnorm(q), 1.0, 1e-15) << j << " " << i;
      const double from0 = angle_between(q0, q), to1 = angle_between(q, q1);
      if (!lerp) {
        EXPECT_NEAR(from0, w[size_t(i)] * total, 1e-12) << j << " " << i;
        EXPECT_NEAR(to1, (1 - w[size_t(i)]) * total, 1e-12) << j << " " << i;
      }
      EXPECT_GT(from0, prev) << j << " " << i;                  // monotonic in the weight
      EXPECT_NEAR(from0 + to1, total, 1e-12) << j << " " << i;  // on the arc
      prev = from0;
    }
  }
  EXPECT_GT(slerp_branch, 15);  // the random pairs exercise the sine formula
}
