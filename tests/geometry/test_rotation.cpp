#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <numbers>

#include "teach/core/error.h"
#include "teach/geometry/rotation.h"
#include "tensor_util.h"
#include "test_util.h"

using namespace teach::geometry;
using teach::test::json_tensor;
constexpr double kPi = std::numbers::pi;

namespace {

const nlohmann::json& reference() {
  static const nlohmann::json ref = nlohmann::json::parse(teach::test::run_python("tests/ref/geometry_ref.py"));
  return ref;
}

at::Tensor random_aa(int64_t n, double max_angle, at::ScalarType dtype, uint64_t seed) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  auto axis = torch::randn({n, 3}, gen, torch::kFloat64);
  axis = axis / axis.norm(2, -1, true);
  auto angle = torch::rand({n, 1}, gen, torch::kFloat64) * max_angle;
  return (axis * angle).to(dtype);
}

// Rotations agree as matrices (axis-angle near 180 degrees may flip sign legitimately).
void expect_same_rotation(const at::Tensor& aa_a, const at::Tensor& aa_b, double tol) {
  EXPECT_TENSOR_NEAR(axis_angle_to_matrix(aa_a), axis_angle_to_matrix(aa_b), tol);
}

class RotationTest : public ::testing::TestWithParam<at::ScalarType> {};

}  // namespace

TEST(Rotation, MatchesNumpyRodrigues) {
  auto aa = json_tensor(reference()["aa"]);
  EXPECT_TENSOR_NEAR(axis_angle_to_matrix(aa), json_tensor(reference()["matrix"]), 1e-12);
}

TEST(Rotation, MatrixToQuaternionMatchesBarItzhack) {
  auto R = json_tensor(reference()["matrix"]);
  EXPECT_TENSOR_NEAR(matrix_to_quaternion(R), json_tensor(reference()["quaternion"]), 1e-10);
}

TEST(Rotation, MatrixToAxisAngleMatchesLogMap) {
  auto R = json_tensor(reference()["matrix"]);
  EXPECT_TENSOR_NEAR(matrix_to_axis_angle(R), json_tensor(reference()["log"]), 1e-9);
}

TEST(Rotation, HandValues) {
  // 90 degrees about Z maps +X to +Y.
  auto R = axis_angle_to_matrix(torch::tensor({0.0, 0.0, kPi / 2}, torch::kFloat64));
  auto expected = torch::tensor({0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0}, torch::kFloat64).reshape({3, 3});
  EXPECT_TENSOR_NEAR(R, expected, 1e-15);
  // Its quaternion is (cos 45, 0, 0, sin 45).
  auto q = matrix_to_quaternion(R);
  EXPECT_TENSOR_NEAR(q, torch::tensor({std::sqrt(0.5), 0.0, 0.0, std::sqrt(0.5)}, torch::kFloat64), 1e-15);
  // rot6d keeps rows 0 and 1.
  EXPECT_TENSOR_NEAR(matrix_to_rot6d(R), torch::tensor({0.0, -1.0, 0.0, 1.0, 0.0, 0.0}, torch::kFloat64), 1e-15);
  // rotation_z agrees with the axis-angle route.
  EXPECT_TENSOR_NEAR(rotation_z(torch::tensor(kPi / 2, torch::kFloat64)), expected, 1e-15);
}

TEST_P(RotationTest, RoundTrips) {
  const auto dtype = GetParam();
  const double tol = dtype == torch::kFloat64 ? 1e-10 : 2e-5;
  auto aa = random_aa(500, kPi - 1e-3, dtype, 1);
  auto R = axis_angle_to_matrix(aa);
  EXPECT_EQ(R.scalar_type(), dtype);
  EXPECT_TENSOR_NEAR(matrix_to_axis_angle(R), aa, dtype == torch::kFloat64 ? 1e-9 : 1e-3);
  auto q = axis_angle_to_quaternion(aa);
  EXPECT_TENSOR_NEAR(quaternion_to_axis_angle(q), aa, tol * 10);
  EXPECT_TENSOR_NEAR(quaternion_to_matrix(q), R, tol);
  EXPECT_TENSOR_NEAR(matrix_to_quaternion(R), q, tol * 10);
  EXPECT_TENSOR_NEAR(rot6d_to_matrix(matrix_to_rot6d(R)), R, tol);
  // q and -q are one rotation.
  EXPECT_TENSOR_NEAR(quaternion_to_matrix(-q), R, tol);
  EXPECT_TENSOR_NEAR(quaternion_to_axis_angle(-q), aa, tol * 10);
}

TEST_P(RotationTest, Orthonormal) {
  const auto dtype = GetParam();
  const double tol = dtype == torch::kFloat64 ? 1e-12 : 1e-5;
  auto R = axis_angle_to_matrix(random_aa(200, 10.0, dtype, 2));  // angles beyond 2 pi too
  auto eye = torch::eye(3, torch::TensorOptions().dtype(dtype)).expand_as(R);
  EXPECT_TENSOR_NEAR(torch::matmul(R, R.transpose(-1, -2)), eye, tol);
  EXPECT_TENSOR_NEAR(torch::linalg_det(R.to(torch::kFloat64)), torch::ones({200}, torch::kFloat64), tol);
  // Gram-Schmidt decoding of arbitrary 6-vectors gives rotations.
  auto d6 = torch::randn({200, 6}, torch::TensorOptions().dtype(dtype));
  auto D = rot6d_to_matrix(d6);
  EXPECT_TENSOR_NEAR(torch::matmul(D, D.transpose(-1, -2)), eye, tol * 10);
  EXPECT_TENSOR_NEAR(torch::linalg_det(D.to(torch::kFloat64)), torch::ones({200}, torch::kFloat64), tol * 10);
  // Its first row is the normalized first input row.
  auto a1 = d6.narrow(-1, 0, 3);
  EXPECT_TENSOR_NEAR(D.select(-2, 0), a1 / a1.norm(2, -1, true), tol);
}

TEST_P(RotationTest, Identity) {
  const auto dtype = GetParam();
  auto zero = torch::zeros({4, 3}, torch::TensorOptions().dtype(dtype));
  auto R = axis_angle_to_matrix(zero);
  EXPECT_TENSOR_NEAR(R, torch::eye(3, torch::TensorOptions().dtype(dtype)).expand({4, 3, 3}), 0.0);
  EXPECT_TENSOR_NEAR(matrix_to_axis_angle(R), zero, 0.0);
  auto q = matrix_to_quaternion(R);
  EXPECT_TENSOR_NEAR(q, torch::tensor({1.0, 0.0, 0.0, 0.0}).to(dtype).expand({4, 4}), 0.0);
}

TEST_P(RotationTest, HalfTurn) {
  const auto dtype = GetParam();
  const double tol = dtype == torch::kFloat64 ? 1e-9 : 1e-4;
  // 180 degrees about the axes and diagonals: the axis-angle may come back with either sign.
  auto axes = torch::tensor({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0, -2.0, 3.0},
                            torch::kFloat64)
                  .reshape({5, 3});
  auto aa = (axes / axes.norm(2, -1, true) * kPi).to(dtype);
  auto R = axis_angle_to_matrix(aa);
  auto back = matrix_to_axis_angle(R);
  EXPECT_TENSOR_NEAR(back.norm(2, -1), torch::full({5}, kPi, torch::kFloat64).to(dtype), tol);
  expect_same_rotation(back, aa, tol);
  // R is symmetric with trace -1.
  EXPECT_TENSOR_NEAR(R, R.transpose(-1, -2), tol);
  auto q = matrix_to_quaternion(R);
  EXPECT_TENSOR_NEAR(q.select(-1, 0), torch::zeros({5}, torch::TensorOptions().dtype(dtype)), tol);
  EXPECT_TENSOR_NEAR(quaternion_to_matrix(q), R, tol);
}

TEST_P(RotationTest, TinyAngles) {
  const auto dtype = GetParam();
  for (double angle : {1e-9, 1e-6, 1e-5, 9.9e-5, 1.01e-4, 1e-3}) {
    auto aa = torch::tensor({angle * 0.6, -angle * 0.8, 0.0}, torch::kFloat64).to(dtype);
    auto R = axis_angle_to_matrix(aa);
    // First order: R = I + [aa]x, exact to O(angle^2).
    auto first = torch::eye(3, torch::kFloat64) +
                 torch::tensor({0.0, 0.0, -angle * 0.8, 0.0, 0.0, -angle * 0.6, angle * 0.8, angle * 0.6, 0.0},
                               torch::kFloat64)
                     .reshape({3, 3});
    EXPECT_LE(teach::test::max_abs_diff(R, first), angle * angle + (dtype == torch::kFloat64 ? 1e-15 : 1e-7)) << angle;
    if (dtype == torch::kFloat64) {
      // Relative accuracy survives the round trip even at 1e-9 rad.
      auto back = matrix_to_axis_angle(R);
      EXPECT_LE(teach::test::max_abs_diff(back, aa) / angle, 1e-6) << angle;
      auto q = axis_angle_to_quaternion(aa);
      EXPECT_LE(teach::test::max_abs_diff(quaternion_to_axis_angle(q), aa) / angle, 1e-9) << angle;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(DoubleAndFloat, RotationTest, ::testing::Values(torch::kFloat64, torch::kFloat32),
                         [](const auto& info) { return info.param == torch::kFloat64 ? "double" : "float"; });

TEST(Rotation, HeadingHelpers) {
  // A pure turn about Z: the axis-angle heading is the angle itself.
  auto ang = torch::tensor({0.3, -1.2, 2.9}, torch::kFloat64);
  auto R = rotation_z(ang);
  EXPECT_TENSOR_NEAR(axis_angle_heading(R), ang, 1e-12);
  // The yaw of the body's +Z (forward) for an AMASS-style standing body Rz(psi) Rx(pi/2):
  // body +Z goes to world -Y turned by psi, i.e. yaw psi - pi/2.
  auto stand = axis_angle_to_matrix(torch::tensor({kPi / 2, 0.0, 0.0}, torch::kFloat64));
  auto body_fwd = torch::tensor({0.0, 0.0, 1.0}, torch::kFloat64);
  auto yaw = yaw_of_axis(torch::matmul(R, stand), body_fwd);
  auto expected = torch::atan2(torch::sin(ang - kPi / 2), torch::cos(ang - kPi / 2));
  EXPECT_TENSOR_NEAR(yaw, expected, 1e-12);
}

TEST(Rotation, BatchShapesAndErrors) {
  auto aa = torch::zeros({2, 5, 22, 3}, torch::kFloat32);
  EXPECT_EQ(axis_angle_to_matrix(aa).sizes(), (std::vector<int64_t>{2, 5, 22, 3, 3}));
  EXPECT_EQ(matrix_to_quaternion(axis_angle_to_matrix(aa)).sizes(), (std::vector<int64_t>{2, 5, 22, 4}));
  EXPECT_EQ(matrix_to_rot6d(axis_angle_to_matrix(aa)).sizes(), (std::vector<int64_t>{2, 5, 22, 6}));
  EXPECT_THROW(axis_angle_to_matrix(torch::zeros({4, 2})), teach::Error);
  EXPECT_THROW(matrix_to_quaternion(torch::zeros({3, 4})), teach::Error);
  EXPECT_THROW(rot6d_to_matrix(torch::zeros({5})), teach::Error);
}

TEST(Rotation, QuaternionMultiplyComposes) {
  auto a = random_aa(50, kPi, torch::kFloat64, 3), b = random_aa(50, kPi, torch::kFloat64, 4);
  auto qa = axis_angle_to_quaternion(a), qb = axis_angle_to_quaternion(b);
  EXPECT_TENSOR_NEAR(quaternion_to_matrix(quaternion_multiply(qa, qb)),
                     torch::matmul(axis_angle_to_matrix(a), axis_angle_to_matrix(b)), 1e-12);
}
