#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teach/body/fk.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/geometry/rotation.h"
#include "tensor_util.h"
#include "test_util.h"

using namespace teach::body;
using teach::test::json_tensor;

namespace {

at::Tensor identity_pose(int64_t T) {
  return torch::eye(3, torch::kFloat64).expand({T, kNumJoints, 3, 3}).clone();
}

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

}  // namespace

TEST(Skeleton, Tables) {
  EXPECT_EQ(kJointNames[0], "pelvis");
  EXPECT_EQ(kJointNames[21], "right_wrist");
  for (int i = 1; i < kNumJoints; ++i) EXPECT_LT(kParents[i], i) << "parents precede children";
  EXPECT_EQ(joint_index("left_foot"), kLeftFoot);
  EXPECT_EQ(joint_index("nose"), -1);
  EXPECT_DOUBLE_EQ(kRestOffsets[kLeftKnee][1], -0.375198);
}

TEST(Fk, RestPoseGivesRestJoints) {
  auto trans = torch::zeros({2, 3}, torch::kFloat64);
  trans[1] = torch::tensor({1.0, 2.0, 3.0}, torch::kFloat64);
  auto J = forward_kinematics(identity_pose(2), trans);
  ASSERT_EQ(J.sizes(), (std::vector<int64_t>{2, 22, 3}));
  auto rest = rest_positions();
  for (int j = 0; j < kNumJoints; ++j)
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(J[0][j][k].item<double>(), rest[j][k], 1e-15);
      EXPECT_NEAR(J[1][j][k].item<double>(), rest[j][k] + (k + 1.0), 1e-14);
    }
  // The posed pelvis is exactly trans + offset[0].
  EXPECT_NEAR(J[1][0][1].item<double>(), 2.0 - 0.223333, 1e-15);
}

TEST(Fk, RotatingAJointMovesOnlyItsDescendants) {
  for (int joint : {kLeftKnee, kSpine3, kRightShoulder}) {
    auto rots = identity_pose(1);
    rots[0][joint] = teach::geometry::axis_angle_to_matrix(torch::tensor({0.4, -0.7, 0.2}, torch::kFloat64));
    auto trans = torch::zeros({1, 3}, torch::kFloat64);
    auto rest = forward_kinematics(identity_pose(1), trans);
    auto posed = forward_kinematics(rots, trans);
    for (int j = 0; j < kNumJoints; ++j) {
      const double moved = (posed[0][j] - rest[0][j]).norm().item<double>();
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
  rots[0][kLeftKnee] = teach::geometry::axis_angle_to_matrix(torch::tensor({M_PI / 2, 0.0, 0.0}, torch::kFloat64));
  auto J = forward_kinematics(rots, torch::zeros({1, 3}, torch::kFloat64));
  auto rest = rest_positions();
  const auto& o = kRestOffsets[kLeftAnkle];
  EXPECT_NEAR(J[0][kLeftAnkle][0].item<double>(), rest[kLeftKnee][0] + o[0], 1e-12);
  EXPECT_NEAR(J[0][kLeftAnkle][1].item<double>(), rest[kLeftKnee][1] - o[2], 1e-12);
  EXPECT_NEAR(J[0][kLeftAnkle][2].item<double>(), rest[kLeftKnee][2] + o[1], 1e-12);
}

TEST(Fk, MatchesNumpyOnRandomPoses) {
  auto ref = nlohmann::json::parse(teach::test::run_python("tests/ref/geometry_ref.py"));
  auto rots = json_tensor(ref["fk_rots"]);
  auto J = forward_kinematics(rots, json_tensor(ref["fk_trans"]));
  EXPECT_TENSOR_NEAR(J, json_tensor(ref["fk_joints"]), 1e-6);
  EXPECT_TENSOR_NEAR(J, json_tensor(ref["fk_joints"]), 1e-12);  // double precision throughout
  // float32 input gives the same within float precision.
  auto Jf = forward_kinematics(rots.to(torch::kFloat32), json_tensor(ref["fk_trans"], torch::kFloat32));
  EXPECT_EQ(Jf.scalar_type(), torch::kFloat32);
  EXPECT_TENSOR_NEAR(Jf, json_tensor(ref["fk_joints"]), 1e-5);
}

TEST(Fk, GlobalRotationsAndBatches) {
  auto aa = torch::randn({3, 4, kNumJoints, 3}, torch::kFloat64) * 0.5;
  auto rots = teach::geometry::axis_angle_to_matrix(aa);
  auto trans = torch::randn({3, 4, 3}, torch::kFloat64);
  auto full = forward_kinematics_full(rots, trans);
  ASSERT_EQ(full.joints.sizes(), (std::vector<int64_t>{3, 4, 22, 3}));
  ASSERT_EQ(full.global_R.sizes(), (std::vector<int64_t>{3, 4, 22, 3, 3}));
  // Batched equals per-sequence.
  EXPECT_TENSOR_NEAR(full.joints[1], forward_kinematics(rots[1], trans[1]), 1e-14);
  // G of the left wrist is the product down its chain.
  auto G = rots[0][0][0];
  for (int j : {3, 6, 9, 13, 16, 18, 20})
    G = torch::matmul(G, rots[0][0][j]);
  EXPECT_TENSOR_NEAR(full.global_R[0][0][kLeftWrist], G, 1e-13);
  // A scaled skeleton scales the offsets.
  auto J2 = forward_kinematics(rots, trans, 2.0 * rest_offsets(torch::kFloat64));
  EXPECT_TENSOR_NEAR(J2 - trans.unsqueeze(-2), 2.0 * (full.joints - trans.unsqueeze(-2)), 1e-13);
}

TEST(Fk, RejectsBadShapes) {
  EXPECT_THROW(forward_kinematics(torch::zeros({5, 21, 3, 3}), torch::zeros({5, 3})), teach::Error);
  EXPECT_THROW(forward_kinematics(torch::zeros({5, 22, 3, 3}), torch::zeros({4, 3})), teach::Error);
  EXPECT_THROW(forward_kinematics(torch::zeros({5, 22, 3, 3}), torch::zeros({5, 3}), torch::zeros({21, 3})),
               teach::Error);
}
