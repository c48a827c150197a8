// The behaviour suite's checks (eval/behaviour.h) on hand-made motions whose every quantity is
// known by construction, each on both sides of its threshold; and the suite itself.
#include <gtest/gtest.h>

#include "errors.h"
#include "joint_builder.h"
#include "teach/eval/behaviour.h"

using namespace teach;
using eval::Check;
using test::Builder;

namespace {

eval::CheckValue check(Check c, const Builder& b, std::vector<int64_t> lengths = {}) {
  const auto j = test::flat_joints(b.joints);
  if (lengths.empty()) lengths = {int64_t(b.joints.size() / 22)};
  return eval::run_check(c, j, lengths);
}

}  // namespace

TEST(Behaviour, TravelAndSpeed) {
  const auto pose = test::standing_body();
  Builder still, walk, back, run;
  still.stand(3, pose);
  walk.travel(3, 1.0, 0, pose);    // 3 m
  back.travel(3, 0.4, 180, pose);  // 1.2 m backwards
  run.travel(2, 2.5, 0, pose);
  EXPECT_TRUE(check(Check::stands_still, still).pass);
  EXPECT_FALSE(check(Check::stands_still, walk).pass);
  EXPECT_NEAR(check(Check::walks, walk).value, 2.97, 0.05);
  EXPECT_TRUE(check(Check::walks, walk).pass);
  EXPECT_FALSE(check(Check::walks, back).pass);  // 1.2 m < 1.5
  EXPECT_NEAR(check(Check::walks_backwards, back).value, 1.2, 0.05);
  EXPECT_TRUE(check(Check::walks_backwards, back).pass);
  EXPECT_LT(check(Check::walks_backwards, walk).value, 0);
  EXPECT_NEAR(check(Check::runs, run).value, 2.5, 0.05);
  EXPECT_TRUE(check(Check::runs, run).pass);
  EXPECT_FALSE(check(Check::runs, walk).pass);
}

TEST(Behaviour, TurnsJumpsSquatsKicksArms) {
  const auto pose = test::standing_body();
  Builder around, left, right, small;
  around.turn(3, 170, pose);
  left.turn(3, 80, pose);
  right.turn(3, -80, pose);
  small.turn(3, 40, pose);
  EXPECT_NEAR(check(Check::turns_around, around).value, 170 * 80.0 / 90.0, 6);  // first/last 10 frames averaged
  EXPECT_TRUE(check(Check::turns_around, around).pass);
  EXPECT_FALSE(check(Check::turns_around, left).pass);
  EXPECT_TRUE(check(Check::turns_left, left).pass);
  EXPECT_FALSE(check(Check::turns_left, right).pass);
  EXPECT_TRUE(check(Check::turns_right, right).pass);
  EXPECT_FALSE(check(Check::turns_left, small).pass);
  Builder jump, hop;
  jump.stand(0.5, pose), jump.jump(0.5, 0.3, pose), jump.stand(1, pose);
  hop.stand(0.5, pose), hop.jump(0.5, 0.1, pose), hop.stand(1, pose);
  EXPECT_NEAR(check(Check::jumps, jump).value, 0.3, 0.01);
  EXPECT_TRUE(check(Check::jumps, jump).pass);
  EXPECT_FALSE(check(Check::jumps, hop).pass);
  Builder squat;
  squat.stand(1, pose);
  squat.stand(1, test::with(pose, [](auto& p) {
                for (int j : {0, 1, 2, 3, 6, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21}) p[size_t(j)].z -= 0.3;
              }));
  EXPECT_NEAR(check(Check::squats, squat).value, 0.3, 1e-9);
  EXPECT_TRUE(check(Check::squats, squat).pass);
  EXPECT_FALSE(check(Check::squats, jump).pass);
  Builder kick;
  kick.stand(1, pose);
  kick.stand(0.3, test::with(pose, [](auto& p) { p[body::kRightAnkle].z = 0.5, p[body::kRightFoot].z = 0.55; }));
  EXPECT_TRUE(check(Check::kicks, kick).pass);
  EXPECT_FALSE(check(Check::kicks, squat).pass);
  Builder both, right_arm;
  both.stand(
      1, test::with(pose, [](auto& p) { p[body::kLeftWrist].z = p[body::kRightWrist].z = p[body::kHead].z + 0.1; }));
  right_arm.stand(1, test::with(pose, [](auto& p) { p[body::kRightWrist].z = p[body::kHead].z + 0.1; }));
  EXPECT_TRUE(check(Check::raises_both_arms, both).pass);
  EXPECT_FALSE(check(Check::raises_both_arms, right_arm).pass);
  EXPECT_TRUE(check(Check::raises_right_arm, right_arm).pass);
  Builder still;
  still.stand(1, pose);
  EXPECT_FALSE(check(Check::raises_right_arm, still).pass);
  // Waving: the right wrist over its shoulder, swinging 15 cm either side at 2 Hz.
  Builder wave, held;
  for (int i = 0; i < 90; ++i) {
    auto p = pose;
    p[body::kRightWrist] = p[body::kRightShoulder] + Vec3{0.15 * std::sin(2 * kPi * 2.0 * i / 30), 0, 0.25};
    wave.frame(p);
    p[body::kRightWrist] = p[body::kRightShoulder] + Vec3{0, 0, 0.25};
    held.frame(p);
  }
  EXPECT_GE(check(Check::waves_right, wave).value, 10);
  EXPECT_TRUE(check(Check::waves_right, wave).pass);
  EXPECT_FALSE(check(Check::waves_right, held).pass);
}

TEST(Behaviour, Compositions) {
  const auto pose = test::standing_body();
  Builder slows, keeps;
  slows.travel(3, 1.2, 0, pose), slows.travel(1, 0.3, 0, pose), slows.stand(2, pose);
  keeps.travel(3, 1.2, 0, pose), keeps.travel(3, 1.0, 0, pose);
  EXPECT_TRUE(check(Check::slows_down, slows, {90, 90}).pass);
  EXPECT_NEAR(check(Check::slows_down, slows, {90, 90}).value, 0, 0.01);
  EXPECT_FALSE(check(Check::slows_down, keeps, {90, 90}).pass);
  Builder back, on;
  back.travel(3, 1.2, 0, pose), back.turn(2, 180, pose), back.travel(3, 1.2, 0, pose);
  on.travel(3, 1.2, 0, pose), on.stand(2, pose), on.travel(3, 1.2, 0, pose);
  EXPECT_NEAR(check(Check::comes_back, back, {90, 60, 90}).value, -1, 1e-6);
  EXPECT_TRUE(check(Check::comes_back, back, {90, 60, 90}).pass);
  EXPECT_FALSE(check(Check::comes_back, on, {90, 60, 90}).pass);
  Builder sj;
  sj.stand(2, pose), sj.stand(0.5, pose), sj.jump(0.5, 0.3, pose), sj.stand(1, pose);
  EXPECT_TRUE(check(Check::stands_then_jumps, sj, {60, 60}).pass);
  EXPECT_FALSE(check(Check::stands_then_jumps, slows, {90, 90}).pass);
  test::expect_error_with([&] { check(Check::comes_back, back, {90, 150}); }, "needs 3 actions");
  test::expect_error_with([&] { check(Check::walks, back, {10}); }, "do not sum");
}

TEST(Behaviour, TheSuiteIsWellFormed) {
  const auto& suite = eval::behaviour_suite();
  EXPECT_GE(suite.size(), 16u);
  for (const auto& c : suite) {
    EXPECT_EQ(c.real_labels.size(), c.actions.size()) << c.name;
    EXPECT_LT(c.tested_action, c.actions.size()) << c.name;
    for (const auto& a : c.actions) EXPECT_GT(a.frames, 15) << c.name;
  }
}

TEST(Behaviour, TorsoTilt) {
  // Two frames: pelvis at 0.9 m with the neck straight above it, then the neck 0.5 m ahead at
  // the same height (lying flat): 0 and 90 degrees.
  std::vector<double> j(2 * 22 * 3, 0.0);
  j[2] = 0.9, j[12 * 3 + 2] = 1.4;
  j[66 + 2] = 0.9, j[66 + 12 * 3] = 0.5, j[66 + 12 * 3 + 2] = 0.9;
  EXPECT_NEAR(teach::eval::max_torso_tilt_deg({j.begin(), j.begin() + 66}), 0.0, 1e-9);
  EXPECT_NEAR(teach::eval::max_torso_tilt_deg(j), 90.0, 1e-9);
}
