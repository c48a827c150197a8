// Rotation conversions on single rotations (double precision, no tensor library). The old
// LibTorch version also ran every property test on float32 tensors; the library is double
// only now, so the float parameterization is gone (only rot6d_to_matrix still takes float
// input, checked in Rot6dFromFloatInput).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "arrays.h"
#include "teach/core/mat3.h"
#include "teach/geometry/rotation.h"
#include "test_util.h"

using namespace teach::geometry;
using teach::Mat3;
using teach::Vec3;
using teach::test::json_array;
using teach::test::max_abs_diff;
constexpr double kPi = std::numbers::pi;

namespace {

const nlohmann::json& reference() {
  static const nlohmann::json ref = nlohmann::json::parse(teach::test::run_python("tests/ref/geometry_ref.py"));
  return ref;
}

std::array<double, 3> arr(const Vec3& v) { return {v.x, v.y, v.z}; }
std::array<double, 4> arr(const Quat& q) { return {q.w, q.x, q.y, q.z}; }
Quat neg(const Quat& q) { return {-q.w, -q.x, -q.y, -q.z}; }
double qnorm(const Quat& q) { return std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z); }
double det(const Mat3& R) {
  return R(0, 0) * (R(1, 1) * R(2, 2) - R(1, 2) * R(2, 1)) - R(0, 1) * (R(1, 0) * R(2, 2) - R(1, 2) * R(2, 0)) +
         R(0, 2) * (R(1, 0) * R(2, 1) - R(1, 1) * R(2, 0));
}

// Uniformly random axes (normalized Gaussian vectors) times angles uniform in [0, max_angle).
std::vector<Vec3> random_aa(int n, double max_angle, uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, max_angle);
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) {
    Vec3 axis{normal(gen), normal(gen), normal(gen)};
    axis = (1.0 / teach::norm(axis)) * axis;
    out.push_back(uniform(gen) * axis);
  }
  return out;
}

// Rotations agree as matrices (axis-angle near 180 degrees may flip sign legitimately).
void expect_same_rotation(const Vec3& aa_a, const Vec3& aa_b, double tol) {
  EXPECT_ALL_NEAR(axis_angle_to_matrix(aa_a).m, axis_angle_to_matrix(aa_b).m, tol);
}

}  // namespace

TEST(Rotation, MatchesNumpyRodrigues) {
  auto aa = json_array(reference()["aa"]);
  auto expected = json_array(reference()["matrix"]);
  ASSERT_EQ(aa.shape, (std::vector<int64_t>{64, 3}));
  std::vector<Mat3> got;
  for (size_t i = 0; i < aa.size() / 3; ++i) got.push_back(axis_angle_to_matrix(teach::test::vec3_at(aa, i)));
  EXPECT_ALL_NEAR(teach::test::flat(got), expected.v, 1e-12);
}

TEST(Rotation, MatrixToQuaternionMatchesBarItzhack) {
  auto R = json_array(reference()["matrix"]);
  auto expected = json_array(reference()["quaternion"]);
  std::vector<double> got;
  for (size_t i = 0; i < R.size() / 9; ++i) {
    auto q = arr(matrix_to_quaternion(teach::test::mat3_at(R, i)));
    got.insert(got.end(), q.begin(), q.end());
  }
  EXPECT_ALL_NEAR(got, expected.v, 1e-10);
}

TEST(Rotation, MatrixToAxisAngleMatchesLogMap) {
  auto R = json_array(reference()["matrix"]);
  auto expected = json_array(reference()["log"]);
  std::vector<Vec3> got;
  for (size_t i = 0; i < R.size() / 9; ++i) got.push_back(matrix_to_axis_angle(teach::test::mat3_at(R, i)));
  EXPECT_ALL_NEAR(teach::test::flat(got), expected.v, 1e-9);
}

TEST(Rotation, HandValues) {
  // 90 degrees about Z maps +X to +Y.
  auto R = axis_angle_to_matrix({0.0, 0.0, kPi / 2});
  const std::array<double, 9> expected = {0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0};
  EXPECT_ALL_NEAR(R.m, expected, 1e-15);
  // Its quaternion is (cos 45, 0, 0, sin 45).
  auto q = matrix_to_quaternion(R);
  EXPECT_ALL_NEAR(arr(q), (std::array<double, 4>{std::sqrt(0.5), 0.0, 0.0, std::sqrt(0.5)}), 1e-15);
  // rot6d keeps rows 0 and 1.
  EXPECT_ALL_NEAR(matrix_to_rot6d(R), (std::array<double, 6>{0.0, -1.0, 0.0, 1.0, 0.0, 0.0}), 1e-15);
  // rotation_z agrees with the axis-angle route.
  EXPECT_ALL_NEAR(rotation_z(kPi / 2).m, expected, 1e-15);
}

TEST(Rotation, RoundTrips) {
  const double tol = 1e-10;
  for (const Vec3& aa : random_aa(500, kPi - 1e-3, 1)) {
    auto R = axis_angle_to_matrix(aa);
    EXPECT_ALL_NEAR(arr(matrix_to_axis_angle(R)), arr(aa), 1e-9);
    auto q = axis_angle_to_quaternion(aa);
    EXPECT_ALL_NEAR(arr(quaternion_to_axis_angle(q)), arr(aa), tol * 10);
    EXPECT_ALL_NEAR(quaternion_to_matrix(q).m, R.m, tol);
    EXPECT_ALL_NEAR(arr(matrix_to_quaternion(R)), arr(q), tol * 10);
    auto d6 = matrix_to_rot6d(R);
    EXPECT_ALL_NEAR(rot6d_to_matrix(d6.data()).m, R.m, tol);
    // q and -q are one rotation.
    EXPECT_ALL_NEAR(quaternion_to_matrix(neg(q)).m, R.m, tol);
    EXPECT_ALL_NEAR(arr(quaternion_to_axis_angle(neg(q))), arr(aa), tol * 10);
    // The quaternions returned are standardized (w >= 0) and unit.
    EXPECT_GE(q.w, 0.0);
    EXPECT_GE(matrix_to_quaternion(R).w, 0.0);
    EXPECT_NEAR(qnorm(matrix_to_quaternion(R)), 1.0, 1e-15);
    // The angle stays in [0, pi].
    EXPECT_LE(teach::norm(matrix_to_axis_angle(R)), kPi);
  }
}

TEST(Rotation, Orthonormal) {
  const double tol = 1e-12;
  const Mat3 eye = Mat3::identity();
  for (const Vec3& aa : random_aa(200, 10.0, 2)) {  // angles beyond 2 pi too
    auto R = axis_angle_to_matrix(aa);
    EXPECT_ALL_NEAR((R * R.transpose()).m, eye.m, tol);
    EXPECT_NEAR(det(R), 1.0, tol);
  }
  // Gram-Schmidt decoding of arbitrary 6-vectors gives rotations.
  std::mt19937_64 gen(5);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 200; ++i) {
    std::array<double, 6> d6;
    for (auto& v : d6) v = normal(gen);
    auto D = rot6d_to_matrix(d6.data());
    EXPECT_ALL_NEAR((D * D.transpose()).m, eye.m, tol * 10);
    EXPECT_NEAR(det(D), 1.0, tol * 10);
    // Its first row is the normalized first input row.
    const Vec3 a1{d6[0], d6[1], d6[2]};
    EXPECT_ALL_NEAR((std::array<double, 3>{D(0, 0), D(0, 1), D(0, 2)}), arr((1.0 / teach::norm(a1)) * a1), tol);
    // Its second row lies in the plane of the two input rows, on the side of a2.
    const Vec3 a2{d6[3], d6[4], d6[5]}, b2{D(1, 0), D(1, 1), D(1, 2)};
    EXPECT_NEAR(teach::dot(teach::cross(a1, a2), b2), 0.0, tol * 10);
    EXPECT_GT(teach::dot(a2, b2), 0.0);
  }
}

TEST(Rotation, Rot6dFromFloatInput) {
  // The float instantiation (the network's output buffers) decodes exactly like the same
  // numbers given as double: the conversion happens before any arithmetic.
  std::mt19937_64 gen(6);
  std::normal_distribution<float> normal;
  for (int i = 0; i < 50; ++i) {
    std::array<float, 6> f;
    for (auto& v : f) v = normal(gen);
    std::array<double, 6> d;
    for (int k = 0; k < 6; ++k) d[size_t(k)] = f[size_t(k)];
    EXPECT_EQ(rot6d_to_matrix(f.data()), rot6d_to_matrix(d.data()));
  }
}

TEST(Rotation, Identity) {
  const Vec3 zero{0.0, 0.0, 0.0};
  auto R = axis_angle_to_matrix(zero);
  EXPECT_ALL_NEAR(R.m, Mat3::identity().m, 0.0);
  EXPECT_ALL_NEAR(arr(matrix_to_axis_angle(R)), arr(zero), 0.0);
  auto q = matrix_to_quaternion(R);
  EXPECT_ALL_NEAR(arr(q), (std::array<double, 4>{1.0, 0.0, 0.0, 0.0}), 0.0);
  EXPECT_ALL_NEAR(arr(axis_angle_to_quaternion(zero)), arr(Quat{}), 0.0);
  EXPECT_ALL_NEAR(arr(quaternion_to_axis_angle(Quat{})), arr(zero), 0.0);
  EXPECT_ALL_NEAR(quaternion_to_matrix(Quat{}).m, Mat3::identity().m, 0.0);
  EXPECT_ALL_NEAR(rotation_z(0.0).m, Mat3::identity().m, 0.0);
}

TEST(Rotation, HalfTurn) {
  const double tol = 1e-9;
  // 180 degrees about the axes and diagonals: the axis-angle may come back with either sign.
  const std::vector<Vec3> axes = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, -2, 3}};
  for (const Vec3& axis : axes) {
    const Vec3 aa = (kPi / teach::norm(axis)) * axis;
    auto R = axis_angle_to_matrix(aa);
    auto back = matrix_to_axis_angle(R);
    EXPECT_NEAR(teach::norm(back), kPi, tol);
    expect_same_rotation(back, aa, tol);
    // R is symmetric with trace -1.
    EXPECT_ALL_NEAR(R.m, R.transpose().m, tol);
    EXPECT_NEAR(R(0, 0) + R(1, 1) + R(2, 2), -1.0, tol);
    auto q = matrix_to_quaternion(R);
    EXPECT_NEAR(q.w, 0.0, tol);
    EXPECT_ALL_NEAR(quaternion_to_matrix(q).m, R.m, tol);
  }
}

TEST(Rotation, TinyAngles) {
  for (double angle : {1e-9, 1e-6, 1e-5, 9.9e-5, 1.01e-4, 1e-3}) {
    const Vec3 aa{angle * 0.6, -angle * 0.8, 0.0};
    auto R = axis_angle_to_matrix(aa);
    // First order: R = I + [aa]x, exact to O(angle^2).
    const std::array<double, 9> first = {1.0, 0.0, -angle * 0.8, 0.0, 1.0, -angle * 0.6, angle * 0.8, angle * 0.6, 1.0};
    EXPECT_LE(max_abs_diff(R.m, first), angle * angle + 1e-15) << angle;
    // Relative accuracy survives the round trip even at 1e-9 rad.
    auto back = matrix_to_axis_angle(R);
    EXPECT_LE(max_abs_diff(arr(back), arr(aa)) / angle, 1e-6) << angle;
    auto q = axis_angle_to_quaternion(aa);
    EXPECT_LE(max_abs_diff(arr(quaternion_to_axis_angle(q)), arr(aa)) / angle, 1e-9) << angle;
  }
}

TEST(Rotation, HeadingHelpers) {
  // The yaw of the body's +Z (forward) for an AMASS-style standing body Rz(psi) Rx(pi/2):
  // body +Z goes to world -Y turned by psi, i.e. yaw psi - pi/2.
  const auto stand = axis_angle_to_matrix({kPi / 2, 0.0, 0.0});
  const Vec3 body_fwd{0.0, 0.0, 1.0};
  for (double ang : {0.3, -1.2, 2.9}) {
    // A pure turn about Z: the axis-angle heading is the angle itself.
    auto R = rotation_z(ang);
    EXPECT_NEAR(axis_angle_heading(R), ang, 1e-12) << ang;
    const double yaw = yaw_of_axis(R * stand, body_fwd);
    EXPECT_NEAR(yaw, std::atan2(std::sin(ang - kPi / 2), std::cos(ang - kPi / 2)), 1e-12) << ang;
  }
}

TEST(Rotation, QuaternionNormalizeAndStandardize) {
  // (Old batched tests got these through the tensor functions; now they are their own API.)
  const Quat q{-0.5, 1.0, -2.0, 0.25};
  auto s = quaternion_standardize(q);
  EXPECT_ALL_NEAR(arr(s), (std::array<double, 4>{0.5, -1.0, 2.0, -0.25}), 0.0);
  EXPECT_EQ(quaternion_standardize(s), s);  // already standardized: unchanged
  auto n = quaternion_normalize(q);
  const double len = qnorm(q);
  EXPECT_ALL_NEAR(arr(n), (std::array<double, 4>{0.5 / len, -1.0 / len, 2.0 / len, -0.25 / len}), 1e-15);
  EXPECT_NEAR(qnorm(n), 1.0, 1e-15);
  // quaternion_to_matrix normalizes first: a scaled or negated quaternion is the same rotation.
  const Quat unit = quaternion_normalize({0.3, -0.4, 0.5, 0.6});
  const Mat3 R = quaternion_to_matrix(unit);
  for (double scale : {3.7, 0.01, -2.0}) {
    const Quat scaled{unit.w * scale, unit.x * scale, unit.y * scale, unit.z * scale};
    SCOPED_TRACE(scale);
    EXPECT_ALL_NEAR(quaternion_to_matrix(scaled).m, R.m, 1e-15);
  }
}

TEST(Rotation, QuaternionMultiplyComposes) {
  auto a = random_aa(50, kPi, 3), b = random_aa(50, kPi, 4);
  for (size_t i = 0; i < a.size(); ++i) {
    auto qa = axis_angle_to_quaternion(a[i]), qb = axis_angle_to_quaternion(b[i]);
    EXPECT_ALL_NEAR(quaternion_to_matrix(quaternion_multiply(qa, qb)).m,
                    (axis_angle_to_matrix(a[i]) * axis_angle_to_matrix(b[i])).m, 1e-12);
  }
  // The identity is neutral on both sides.
  auto q = axis_angle_to_quaternion(a[0]);
  EXPECT_ALL_NEAR(arr(quaternion_multiply(Quat{}, q)), arr(q), 0.0);
  EXPECT_ALL_NEAR(arr(quaternion_multiply(q, Quat{})), arr(q), 0.0);
}
