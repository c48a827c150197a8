#include <gtest/gtest.h>

#include <numbers>

#include "teach/body/fk.h"
#include "teach/body/motion.h"
#include "teach/body/tpose.h"
#include "teach/core/error.h"
#include "teach/geometry/rotation.h"

using namespace teach;

namespace {

// Joints of `T` frames of the SMPL body stood up in the Z-up world: its rest pose (a T-pose),
// or with both arms lowered by `lower_deg` about the body's forward axis.
std::vector<Vec3> body_frames(int64_t T, double lower_deg) {
  body::Motion m;
  const double a = lower_deg * std::numbers::pi / 180;
  for (int64_t t = 0; t < T; ++t) {
    m.rots.push_back(geometry::axis_angle_to_matrix({std::numbers::pi / 2, 0, 0}));
    for (int j = 1; j < body::kNumJoints; ++j) {
      // Body frame: +X left, +Z forward; lowering the left arm is a turn of -a about +Z.
      Vec3 aa{};
      if (j == body::kLeftShoulder) aa = {0, 0, -a};
      if (j == body::kRightShoulder) aa = {0, 0, a};
      m.rots.push_back(geometry::axis_angle_to_matrix(aa));
    }
    m.trans.push_back({0, 0, 0.95});
  }
  return body::forward_kinematics(m.rots, m.trans);
}

}  // namespace

TEST(TPose, TheRestPoseIsATPoseAndLoweredArmsAreNot) {
  EXPECT_TRUE(body::is_tpose(body_frames(1, 0)));
  EXPECT_TRUE(body::is_tpose(body_frames(1, 15)));    // within 25 degrees of horizontal
  EXPECT_FALSE(body::is_tpose(body_frames(1, 40)));   // arms half lowered
  EXPECT_FALSE(body::is_tpose(body_frames(1, 80)));   // arms at the sides
  EXPECT_FALSE(body::is_tpose(body_frames(1, -60)));  // arms raised
  EXPECT_THROW(body::is_tpose(std::vector<Vec3>(21)), Error);
}

TEST(TPose, OnlyALeadingRunOfTenFramesOrMoreCounts) {
  auto joints = body_frames(15, 0);
  const auto moving = body_frames(20, 80);
  joints.insert(joints.end(), moving.begin(), moving.end());
  EXPECT_EQ(body::leading_tpose_frames(joints), 15);
  // A T-pose later in the clip is an action (arms out), not calibration: nothing is dropped.
  auto late = body_frames(20, 80);
  const auto out = body_frames(15, 0);
  late.insert(late.end(), out.begin(), out.end());
  EXPECT_EQ(body::leading_tpose_frames(late), 0);
  // Five frames are an arm movement passing through horizontal.
  auto brief = body_frames(5, 0);
  brief.insert(brief.end(), moving.begin(), moving.end());
  EXPECT_EQ(body::leading_tpose_frames(brief), 0);
  EXPECT_EQ(body::leading_tpose_frames(body_frames(12, 0)), 12);  // all of it (prepare drops such a clip)
}
