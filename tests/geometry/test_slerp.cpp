#include <gtest/gtest.h>
#include <torch/torch.h>

#include <numbers>

#include "teach/geometry/rotation.h"
#include "teach/geometry/slerp.h"
#include "tensor_util.h"
#include "test_util.h"

using namespace teach::geometry;
using teach::test::json_tensor;

TEST(Slerp, MatchesNumpyReference) {
  auto ref = nlohmann::json::parse(teach::test::run_python("tests/ref/geometry_ref.py"));
  auto out = slerp(json_tensor(ref["slerp_q0"]), json_tensor(ref["slerp_q1"]), json_tensor(ref["slerp_t"]));
  EXPECT_TENSOR_NEAR(out, json_tensor(ref["slerp"]), 1e-12);
}

TEST(Slerp, EndpointsAndHalfway) {
  auto q0 = axis_angle_to_quaternion(torch::tensor({0.0, 0.0, 0.0}, torch::kFloat64));
  auto q1 = axis_angle_to_quaternion(torch::tensor({0.0, 0.0, std::numbers::pi / 2}, torch::kFloat64));
  auto t = [](double v) { return torch::tensor(v, torch::kFloat64); };
  EXPECT_TENSOR_NEAR(slerp(q0, q1, t(0.0)), q0, 1e-15);
  EXPECT_TENSOR_NEAR(slerp(q0, q1, t(1.0)), q1, 1e-15);
  // Halfway between 0 and 90 degrees about Z is 45 degrees: constant angular speed.
  auto half = axis_angle_to_quaternion(torch::tensor({0.0, 0.0, std::numbers::pi / 4}, torch::kFloat64));
  EXPECT_TENSOR_NEAR(slerp(q0, q1, t(0.5)), half, 1e-15);
  auto third = quaternion_to_axis_angle(slerp(q0, q1, t(1.0 / 3)));
  EXPECT_NEAR(third[2].item<double>(), std::numbers::pi / 6, 1e-14);
}

TEST(Slerp, TakesTheShortArc) {
  // -q1 is the same rotation; slerp towards it must not go the long way round.
  auto q0 = axis_angle_to_quaternion(torch::tensor({0.0, 0.0, 0.2}, torch::kFloat64));
  auto q1 = axis_angle_to_quaternion(torch::tensor({0.0, 0.0, 1.0}, torch::kFloat64));
  auto a = slerp(q0, q1, torch::tensor(0.5, torch::kFloat64));
  auto b = slerp(q0, -q1, torch::tensor(0.5, torch::kFloat64));
  EXPECT_TENSOR_NEAR(quaternion_to_matrix(a), quaternion_to_matrix(b), 1e-14);
  EXPECT_NEAR(quaternion_to_axis_angle(b)[2].item<double>(), 0.6, 1e-14);
}

TEST(Slerp, LerpBelowThreshold) {
  // 1 - dot < 0.01 switches to the normalized lerp: check on both sides of the threshold.
  auto q0 = torch::tensor({1.0, 0.0, 0.0, 0.0}, torch::kFloat64);
  const double t = 0.3;
  for (double dot : {0.995, 0.985}) {
    auto q1 = torch::tensor({dot, std::sqrt(1 - dot * dot), 0.0, 0.0}, torch::kFloat64);
    auto got = slerp(q0, q1, torch::tensor(t, torch::kFloat64));
    at::Tensor expected;
    if (1 - dot < 0.01) {
      expected = (1 - t) * q0 + t * q1;
      expected = expected / expected.norm();
    } else {
      const double om = std::acos(dot);
      expected = std::sin((1 - t) * om) / std::sin(om) * q0 + std::sin(t * om) / std::sin(om) * q1;
    }
    EXPECT_TENSOR_NEAR(got, expected, 1e-15);
  }
  // Identical inputs stay put (no division by sin 0).
  auto same = slerp(q0, q0, torch::tensor(0.7, torch::kFloat64));
  EXPECT_TENSOR_NEAR(same, q0, 1e-15);
}

TEST(Slerp, Weights) {
  auto w = slerp_weights(8, torch::kFloat64);
  ASSERT_EQ(w.size(0), 8);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(w[i].item<double>(), (i + 1) / 9.0, 1e-15);
  EXPECT_EQ(slerp_weights(0, torch::kFloat32).size(0), 0);
}

TEST(Slerp, Batched) {
  // (W, 22, 4): one weight per gap frame broadcast over joints.
  auto q0 = axis_angle_to_quaternion(torch::randn({22, 3}, torch::kFloat64));
  auto q1 = axis_angle_to_quaternion(torch::randn({22, 3}, torch::kFloat64));
  auto w = slerp_weights(8, torch::kFloat64).reshape({8, 1});
  auto out = slerp(q0.expand({8, 22, 4}), q1.expand({8, 22, 4}), w.expand({8, 22}));
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{8, 22, 4}));
  for (int i = 0; i < 8; ++i)
    EXPECT_TENSOR_NEAR(out[i], slerp(q0, q1, w[i][0].expand({22})), 1e-15);
}
