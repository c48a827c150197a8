// Playing a motion faster or slower (teach/body/retime.h, issue 19's speed augmentation), by
// hand cases: a constant turn and a constant walk are retimed exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "teach/body/motion.h"
#include "teach/body/retime.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/geometry/rotation.h"

using namespace teach;
using namespace teach::body;

namespace {

// F frames: the root turning by `rate` rad per frame about z and walking 1 cm per frame along
// y; the left knee bending by `rate` / 2 per frame about x; the other joints at rest.
body::Motion turning_walk(int64_t F, double rate) {
  body::Motion m;
  for (int64_t f = 0; f < F; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      Mat3 r = geometry::axis_angle_to_matrix({0, 0, 0});
      if (j == 0) r = geometry::axis_angle_to_matrix({0, 0, rate * double(f)});
      if (j == 4) r = geometry::axis_angle_to_matrix({rate / 2 * double(f), 0, 0});
      m.rots.push_back(r);
    }
    m.trans.push_back({0, 0.01 * double(f), 0.9});
  }
  return m;
}

double max_diff(const Mat3& a, const Mat3& b) {
  double d = 0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(a(r, c) - b(r, c)));
  return d;
}

// Frame k of `got` is frame k * speed of a turning_walk of the same rate (at fractional
// frames: the same formulas, which is what slerp and lerp give for a constant rate). Slerp
// takes the normalized lerp for steps under ~16 degrees (DEFINITIONS §6.2), off the arc by
// 3e-5 rad at most for the 0.2 rad steps here, hence 1e-4.
void expect_retimed(const body::Motion& got, double speed, double rate) {
  constexpr double kTol = 1e-4;
  for (int64_t k = 0; k < got.frames(); ++k) {
    const double t = double(k) * speed;
    EXPECT_LT(max_diff(got.rots[size_t(k * kNumJoints)], geometry::axis_angle_to_matrix({0, 0, rate * t})), kTol)
        << "root, frame " << k;
    EXPECT_LT(max_diff(got.rots[size_t(k * kNumJoints + 4)], geometry::axis_angle_to_matrix({rate / 2 * t, 0, 0})),
              kTol)
        << "knee, frame " << k;
    EXPECT_NEAR(got.trans[size_t(k)].y, 0.01 * t, 1e-12) << k;
    EXPECT_EQ(got.trans[size_t(k)].z, 0.9);
  }
}

}  // namespace

TEST(Retime, SpeedOneIsTheMotionItself) {
  const auto m = turning_walk(12, 0.1);
  const auto r = retime_motion(m, 1.0);
  ASSERT_EQ(r.frames(), 12);
  for (size_t i = 0; i < m.rots.size(); ++i) EXPECT_EQ(max_diff(r.rots[i], m.rots[i]), 0.0) << i;
}

TEST(Retime, FrameKIsTheSourceAtKTimesTheSpeed) {
  // 11 source frames. At 2: frames 0, 2, ..., 10; at 1.5: times 0, 1.5, ..., 9 (half of them
  // between two source frames); at 0.5: every other frame halfway; at 0.9 (the augmentation's
  // kind of factor): floor(10 / 0.9) + 1 = 12 frames.
  struct Case {
    double speed, rate;
    int64_t frames;
  };
  for (const auto& c : {Case{2.0, 0.1, 6}, Case{1.5, 0.1, 7}, Case{0.5, 0.2, 21}, Case{0.9, 0.2, 12}}) {
    SCOPED_TRACE(c.speed);
    const auto r = retime_motion(turning_walk(11, c.rate), c.speed);
    ASSERT_EQ(r.frames(), c.frames);
    expect_retimed(r, c.speed, c.rate);
  }
}

TEST(Retime, RefusesBadSpeedsAndMotions) {
  const auto m = turning_walk(5, 0.1);
  for (double s : {0.0, -1.0, 0.2, 4.5, std::numeric_limits<double>::quiet_NaN()})
    EXPECT_THROW(retime_motion(m, s), Error) << s;
  EXPECT_THROW(retime_motion(body::Motion{}, 1.1), Error);
  auto broken = m;
  broken.rots.pop_back();
  EXPECT_THROW(retime_motion(broken, 1.1), Error);
  EXPECT_EQ(retime_motion(turning_walk(1, 0.1), 2.0).frames(), 1);
}
