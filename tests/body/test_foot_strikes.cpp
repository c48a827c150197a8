#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "teach/body/foot_strikes.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"

using namespace teach;

namespace {

// frames x 22 joints, all at the origin but the left foot, placed by `foot(t)`.
template <class F>
std::vector<Vec3> with_left_foot(int64_t frames, F foot) {
  std::vector<Vec3> j(size_t(frames * body::kNumJoints), Vec3{0, 0, 0.9});
  for (int64_t t = 0; t < frames; ++t) j[size_t(t * body::kNumJoints + body::kLeftFoot)] = foot(t);
  return j;
}

// A gait at 30 fps with a 30-frame cycle: stance for frames [0, 15) of each cycle (the foot
// planted at 5 cm), swing for [15, 30) (lifted up to 15 cm, carried 0.6 m forward at 1.2 m/s).
Vec3 gait(int64_t t) {
  const int64_t cycle = t / 30, phase = t % 30;
  const double x0 = 0.6 * double(cycle);
  if (phase < 15) return {x0, 0, 0.05};
  const double s = double(phase - 15) / 15.0;
  return {x0 + 0.6 * s, 0, 0.05 + 0.1 * std::sin(M_PI * s)};
}

}  // namespace

TEST(FootStrikes, EachLandingOfAGaitIsAStrike) {
  // The foot lands at frames 30, 60 and 90. Central differences still see the last swing
  // frame at frame 30 (0.6 m/s), so each strike is found at the second stance frame; the
  // stance at frame 0, where the clip begins, has no swing before it.
  const auto strikes = body::foot_strikes(with_left_foot(120, gait), body::kLeftFoot, 30);
  EXPECT_EQ(strikes, (std::vector<int64_t>{31, 61, 91}));
}

TEST(FootStrikes, StandingShufflingAndTheOtherFootHaveNone) {
  // Standing: the foot never leaves the floor.
  EXPECT_TRUE(body::foot_strikes(with_left_foot(90,
                                                [](int64_t) {
                                                  return Vec3{0.1, 0.1, 0.05};
                                                }),
                                 body::kLeftFoot, 30)
                  .empty());
  // A 1-frame lift is a shuffle, not a step: with the central differences its neighbours move
  // too, 3 frames out of contact, fewer than min_swing_frames.
  auto shuffle = [](int64_t t) { return Vec3{0, 0, t == 40 ? 0.2 : 0.05}; };
  EXPECT_TRUE(body::foot_strikes(with_left_foot(90, shuffle), body::kLeftFoot, 30).empty());
  // The right foot of the gait fixture stays at the origin's height (0.9 m): it never strikes.
  EXPECT_TRUE(body::foot_strikes(with_left_foot(120, gait), body::kRightFoot, 30).empty());
}

TEST(FootStrikes, AJumpLandsOnce) {
  // Standing until frame 30, a 15-frame flight straight up (peak 0.3 m), standing again.
  auto jump = [](int64_t t) {
    const double z = (t >= 30 && t < 45) ? 0.05 + 0.3 * std::sin(M_PI * double(t - 30) / 15.0) : 0.05;
    return Vec3{0, 0, z};
  };
  const auto strikes = body::foot_strikes(with_left_foot(90, jump), body::kLeftFoot, 30);
  ASSERT_EQ(strikes.size(), 1u);
  EXPECT_GE(strikes[0], 44);
  EXPECT_LE(strikes[0], 47);
}

TEST(FootStrikes, RefusesMalformedInput) {
  std::vector<Vec3> ragged(23);
  EXPECT_THROW(body::foot_strikes(ragged, body::kLeftFoot, 30), Error);
  EXPECT_THROW(body::foot_strikes(with_left_foot(10, gait), 22, 30), Error);
  EXPECT_THROW(body::foot_strikes(with_left_foot(10, gait), body::kLeftFoot, 0), Error);
}
