#include <gtest/gtest.h>

#include <array>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "arrays.h"
#include "teach/body/fk.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/core/mat3.h"
#include "teach/core/random.h"
#include "teach/geometry/rotation.h"
#include "test_util.h"

using namespace teach;
using namespace teach::body;
using teach::test::flat;
using teach::test::json_array;

namespace {

std::vector<Mat3> identity_pose(int64_t T) { return std::vector<Mat3>(size_t(T * kNumJoints), Mat3::identity()); }

// Rest positions by summing offsets along the chain, written out without FK.
std::array<std::array<double, 3>, kNumJoints> rest_positions() {
  std::array<std::array<double, 3>, kNumJoints> p{};
  for (int i = 0; i < kNumJoints; ++i)
    for (int k = 0; k < 3; ++k) p[i][k] = kRestOffsets[i][k] + (kParents[i] >= 0 ? p[kParents[i]][k] : 0.0);
  return p;
}

bool is_descendant(int j, int of) {
  for (int p = kParents[j]; p >= 0; p = kParents[p])
    if (p == of) return true;
  return false;
}

// Frames [begin, begin + n) of a frames x 22 array.
template <class T>
std::vector<T> frames_of(const std::vector<T>& v, size_t begin, size_t n) {
  return std::vector<T>(v.begin() + begin * kNumJoints, v.begin() + (begin + n) * kNumJoints);
}

}  // namespace

TEST(Skeleton, Tables) {
  EXPECT_EQ(kJointNames[0], "pelvis");
  EXPECT_EQ(kJointNames[21], "right_wrist");
  for (int i = 1; i < kNumJoints; ++i) EXPECT_LT(kParents[i], i) << "parents precede children";
  EXPECT_EQ(joint_index("left_foot"), kLeftFoot);
  EXPECT_EQ(joint_index("nose"), -1);
  EXPECT_DOUBLE_EQ(kRestOffsets[kLeftKnee][1], -0.375198);
  // rest_offsets() holds the same table.
  for (int j = 0; j < kNumJoints; ++j)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(rest_offsets()[j][k], kRestOffsets[j][k]);
}

TEST(Fk, RestPoseGivesRestJoints) {
  const std::vector<Vec3> trans = {{0, 0, 0}, {1.0, 2.0, 3.0}};
  const auto J = forward_kinematics(identity_pose(2), trans);
  ASSERT_EQ(J.size(), size_t(2 * 22));
  auto rest = rest_positions();
  for (int j = 0; j < kNumJoints; ++j)
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(J[j][k], rest[j][k], 1e-15);
      EXPECT_NEAR(J[kNumJoints + j][k], rest[j][k] + (k + 1.0), 1e-14);
    }
  // The posed pelvis is exactly trans + offset[0].
  EXPECT_NEAR(J[kNumJoints + 0][1], 2.0 - 0.223333, 1e-15);
}

TEST(Fk, RotatingAJointMovesOnlyItsDescendants) {
  for (int joint : {kLeftKnee, kSpine3, kRightShoulder}) {
    auto rots = identity_pose(1);
    rots[joint] = geometry::axis_angle_to_matrix(Vec3{0.4, -0.7, 0.2});
    const std::vector<Vec3> trans(1);
    const auto rest = forward_kinematics(identity_pose(1), trans);
    const auto posed = forward_kinematics(rots, trans);
    for (int j = 0; j < kNumJoints; ++j) {
      const double moved = norm(posed[j] - rest[j]);
      if (is_descendant(j, joint))
        EXPECT_GT(moved, 1e-3) << kJointNames[j] << " under " << kJointNames[joint];
      else
        EXPECT_EQ(moved, 0.0) << kJointNames[j] << " is not under " << kJointNames[joint];
    }
  }
}

TEST(Fk, KneeBendByHand) {
  // 90 degrees about +X at the left knee: the shin offset (x, y, z) becomes (x, -z, y).
  auto rots = identity_pose(1);
  rots[kLeftKnee] = geometry::axis_angle_to_matrix(Vec3{M_PI / 2, 0.0, 0.0});
  const auto J = forward_kinematics(rots, std::vector<Vec3>(1));
  auto rest = rest_positions();
  const auto& o = kRestOffsets[kLeftAnkle];
  EXPECT_NEAR(J[kLeftAnkle].x, rest[kLeftKnee][0] + o[0], 1e-12);
  EXPECT_NEAR(J[kLeftAnkle].y, rest[kLeftKnee][1] - o[2], 1e-12);
  EXPECT_NEAR(J[kLeftAnkle].z, rest[kLeftKnee][2] + o[1], 1e-12);
}

TEST(Fk, MatchesNumpyOnRandomPoses) {
  auto ref = nlohmann::json::parse(teach::test::run_python("tests/ref/geometry_ref.py"));
  const auto rots_a = json_array(ref["fk_rots"]), trans_a = json_array(ref["fk_trans"]);
  const auto want = json_array(ref["fk_joints"]);
  ASSERT_EQ(rots_a.shape, (std::vector<int64_t>{5, 22, 3, 3}));
  ASSERT_EQ(trans_a.shape, (std::vector<int64_t>{5, 3}));
  ASSERT_EQ(want.shape, (std::vector<int64_t>{5, 22, 3}));
  std::vector<Mat3> rots(rots_a.size() / 9);
  for (size_t i = 0; i < rots.size(); ++i) rots[i] = test::mat3_at(rots_a, i);
  std::vector<Vec3> trans(trans_a.size() / 3);
  for (size_t i = 0; i < trans.size(); ++i) trans[i] = test::vec3_at(trans_a, i);
  const auto J = flat(forward_kinematics(rots, trans));
  EXPECT_ALL_NEAR(J, want.v, 1e-6);
  EXPECT_ALL_NEAR(J, want.v, 1e-12);  // double precision throughout
  // Input rounded to float32 gives the same within float precision.
  auto rots_f = rots;
  for (auto& R : rots_f)
    for (auto& x : R.m) x = double(float(x));
  auto trans_f = trans;
  for (auto& t : trans_f) t = {double(float(t.x)), double(float(t.y)), double(float(t.z))};
  const auto Jf = flat(forward_kinematics(rots_f, trans_f));
  EXPECT_GT(teach::test::max_abs_diff(Jf, want.v), 0.0);  // the rounding is really exercised
  EXPECT_ALL_NEAR(Jf, want.v, 1e-5);
  // The one-frame form gives the whole-motion form's frames exactly.
  for (size_t t = 0; t < trans.size(); ++t) {
    std::array<Vec3, kNumJoints> p;
    forward_kinematics(&rots[t * kNumJoints], trans[t], p.data());
    for (int j = 0; j < kNumJoints; ++j)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(p[j][k], J[(t * kNumJoints + j) * 3 + k]);
  }
}

TEST(Fk, GlobalRotationsAndBatches) {
  // 3 sequences of 4 frames, standard normal axis-angle * 0.5 and translations (seeded).
  const int B = 3, T = 4;
  NormalStream rng(20221213);
  std::vector<Mat3> rots(size_t(B * T * kNumJoints));
  for (auto& R : rots) {
    const double x = rng.next(), y = rng.next(), z = rng.next();
    R = geometry::axis_angle_to_matrix(Vec3{0.5 * x, 0.5 * y, 0.5 * z});
  }
  std::vector<Vec3> trans(size_t(B * T));
  for (auto& t : trans) {
    const double x = rng.next(), y = rng.next(), z = rng.next();
    t = {x, y, z};
  }
  // All 12 frames at once.
  const auto J = forward_kinematics(rots, trans);
  ASSERT_EQ(J.size(), size_t(B * T * kNumJoints));
  // One sequence alone equals its frames of the whole.
  const auto J1 =
      forward_kinematics(frames_of(rots, T, T), std::vector<Vec3>(trans.begin() + T, trans.begin() + 2 * T));
  EXPECT_ALL_NEAR(flat(J1), flat(frames_of(J, T, T)), 1e-14);
  // The one-frame form with global rotations: same joints; G of the left wrist is the
  // product down its chain.
  std::array<Vec3, kNumJoints> p;
  std::array<Mat3, kNumJoints> G;
  forward_kinematics(&rots[0], trans[0], p.data(), G.data());
  EXPECT_ALL_NEAR(flat(std::vector<Vec3>(p.begin(), p.end())), flat(frames_of(J, 0, 1)), 1e-14);
  Mat3 Gw = rots[0];
  for (int j : {3, 6, 9, 13, 16, 18, 20}) Gw = Gw * rots[j];
  EXPECT_ALL_NEAR(G[kLeftWrist].m, Gw.m, 1e-13);
  EXPECT_ALL_NEAR(G[0].m, rots[0].m, 0.0);
  // A scaled skeleton scales the offsets.
  Offsets twice = rest_offsets();
  for (auto& o : twice) o = 2.0 * o;
  const auto J2 = forward_kinematics(rots, trans, twice);
  std::vector<double> rel2, rel;
  for (size_t f = 0; f < trans.size(); ++f)
    for (int j = 0; j < kNumJoints; ++j) {
      const Vec3 a = J2[f * kNumJoints + j] - trans[f], b = 2.0 * (J[f * kNumJoints + j] - trans[f]);
      rel2.insert(rel2.end(), {a.x, a.y, a.z});
      rel.insert(rel.end(), {b.x, b.y, b.z});
    }
  EXPECT_ALL_NEAR(rel2, rel, 1e-13);
  // The one-frame form takes the offsets too.
  forward_kinematics(&rots[0], trans[0], p.data(), nullptr, twice);
  EXPECT_ALL_NEAR(flat(std::vector<Vec3>(p.begin(), p.end())), flat(frames_of(J2, 0, 1)), 1e-14);
}

TEST(Fk, RejectsBadShapes) {
  EXPECT_THROW(forward_kinematics(std::vector<Mat3>(5 * 21), std::vector<Vec3>(5)), teach::Error);
  EXPECT_THROW(forward_kinematics(std::vector<Mat3>(5 * 22), std::vector<Vec3>(4)), teach::Error);
  EXPECT_THROW(forward_kinematics(std::vector<Mat3>(5 * 22 + 1), std::vector<Vec3>(5)), teach::Error);
  EXPECT_NO_THROW(forward_kinematics(std::vector<Mat3>(5 * 22), std::vector<Vec3>(5)));
  EXPECT_TRUE(forward_kinematics(std::vector<Mat3>{}, std::vector<Vec3>{}).empty());
  // Offsets of the wrong joint count (the old third case) no longer compile: they are a
  // fixed-size array of 22.
  static_assert(std::is_same_v<Offsets, std::array<Vec3, kNumJoints>>);
}
