#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "teach/body/fk.h"
#include "teach/core/error.h"
#include "teach/generate/grounding.h"
#include "teach/geometry/rotation.h"

using namespace teach;

namespace {

// A standing body (rest pose stood up in the Z-up world) whose root height follows `z(t)`
// and that walks forward by `step` m per frame.
body::Motion standing(int64_t T, const std::function<double(int64_t)>& z, double step = 0) {
  body::Motion m;
  const Mat3 up = geometry::axis_angle_to_matrix({std::numbers::pi / 2, 0, 0});
  for (int64_t t = 0; t < T; ++t) {
    m.rots.push_back(up);
    for (int j = 1; j < body::kNumJoints; ++j) m.rots.push_back(Mat3{});
    m.trans.push_back({0, step * double(t), z(t)});
  }
  return m;
}

std::vector<double> lowest(const body::Motion& m) {
  const auto j = body::forward_kinematics(m.rots, m.trans);
  std::vector<double> out(size_t(m.frames()));
  for (int64_t t = 0; t < m.frames(); ++t) {
    out[t] = j[size_t(t * body::kNumJoints)].z;
    for (int k = 1; k < body::kNumJoints; ++k) out[t] = std::min(out[t], j[size_t(t * body::kNumJoints + k)].z);
  }
  return out;
}

// Root height at which the standing rest pose's lowest joint is at the floor.
double floor_height() {
  const auto l = lowest(standing(1, [](int64_t) { return 0.0; }));
  return -l[0];
}

}  // namespace

TEST(Grounding, SunkAndFloatingBodiesStandOnTheFloor) {
  const double h0 = floor_height();
  ASSERT_GT(h0, 0.8);  // the pelvis of a standing SMPL body is about 0.9 m up
  for (double bias : {-0.03, 0.05}) {
    auto m = standing(60, [&](int64_t) { return h0 + bias; });
    generate::ground_motion(m, 30);
    for (double l : lowest(m)) EXPECT_NEAR(l, 0.0, 1e-9) << "bias " << bias;
  }
}

TEST(Grounding, AJumpKeepsItsFlightAndLandsOnTheFloor) {
  // Standing 20 frames, a 0.5 s ballistic jump peaking 0.3 m up, standing 20 frames; the whole
  // motion 2 cm too low. The flight is not contact (the lowest joint moves fast, and where it slows at the
  // apex, it is far above the surrounding floor), so it keeps its height over the floor.
  const double h0 = floor_height(), g = 9.81, vz = std::sqrt(2 * g * 0.3), flight = 2 * vz / g;
  const int64_t F = int64_t(std::lround(flight * 30));
  auto height = [&](int64_t t) {
    if (t < 20 || t >= 20 + F) return 0.0;
    const double s = double(t - 20) / 30;
    return std::max(0.0, vz * s - 0.5 * g * s * s);
  };
  auto m = standing(40 + F, [&](int64_t t) { return h0 - 0.02 + height(t); });
  generate::ground_motion(m, 30);
  const auto l = lowest(m);
  for (int64_t t = 0; t < 40 + F; ++t) EXPECT_NEAR(l[t], height(t), 1e-6) << "frame " << t;
  EXPECT_NEAR(*std::max_element(l.begin(), l.end()), 0.3, 0.01);
}

TEST(Grounding, OffsetsAreSmoothAndNeverLeaveAJointUnderTheFloor) {
  // Standing while the root height wobbles by +-2 cm around 1 cm under the floor.
  const double h0 = floor_height();
  auto m = standing(90, [&](int64_t t) { return h0 - 0.01 + 0.02 * std::sin(double(t) * 0.2); });
  const auto before = lowest(m);
  generate::ground_motion(m, 30);
  for (double l : lowest(m)) EXPECT_GE(l, -1e-9);
  // The stand is slow (0.12 m/s) and within 4 cm of its lowest point, so every frame is
  // contact: the feet rest on the floor up to what smoothing (sigma 2 frames) leaves of the
  // wobble (8 % of it, 1.6 mm).
  for (double l : lowest(m)) EXPECT_LT(l, 0.002);
  EXPECT_LT(*std::min_element(before.begin(), before.end()), -0.025);
}

TEST(Grounding, NoContactShiftsTheLowestPointOntoTheFloor) {
  // Sliding forward at 2 m/s for 1 s (never a contact phase, but no longer than a flight),
  // 4 cm above the floor: one shift for the whole motion.
  const double h0 = floor_height();
  auto m = standing(
      30, [&](int64_t t) { return h0 + 0.04 + 0.001 * double(t); }, 2.0 / 30);
  const auto off = generate::floor_offsets(body::forward_kinematics(m.rots, m.trans), 30);
  ASSERT_EQ(off.size(), 30u);
  for (double o : off) EXPECT_NEAR(o, -0.04, 1e-9);
  EXPECT_TRUE(generate::floor_offsets({}, 30).empty());
}

TEST(Grounding, RefusesJointsThatAreNotWholeFrames) {
  std::vector<Vec3> joints(23);
  EXPECT_THROW(generate::floor_offsets(joints, 30), Error);
}

TEST(Grounding, NoContactForLongerThanAFlightIsSupportedThroughout) {
  // Sliding at 2 m/s (never a contact phase) for 2 s, hovering 5 cm over the floor and slowly
  // rising 3 cm more: longer than any flight, so it is grounded frame by frame to the lowest
  // point of the surrounding second (at most 0.8 cm lower here), not shifted once by the lowest
  // point of all of it (which would leave the end 3 cm up).
  const double h0 = floor_height();
  auto m = standing(
      60, [&](int64_t t) { return h0 + 0.05 + 0.03 * double(t) / 59; }, 2.0 / 30);
  generate::ground_motion(m, 30);
  for (double l : lowest(m)) {
    EXPECT_GE(l, -1e-9);
    EXPECT_LT(l, 0.02);  // floating would be more than 2 cm up for more than a second
  }
}

TEST(Grounding, HoveringLongerThanAFlightIsPutOnTheFloor) {
  // Sliding without contact for 2 s while rising to 20 cm and coming back down: the lowest
  // point of each second is not enough (the rise is slow), so what still hovers more than 2 cm
  // for more than a second is put on the floor.
  const double h0 = floor_height();
  auto m = standing(
      60, [&](int64_t t) { return h0 + 0.2 * std::sin(std::numbers::pi * double(t) / 59); }, 2.0 / 30);
  generate::ground_motion(m, 30);
  const auto l = lowest(m);
  int64_t run = 0, longest = 0;
  for (double x : l) {
    EXPECT_GE(x, -1e-9);
    run = x > 0.02 ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  EXPECT_LE(longest, 30);
  // No pop where the correction starts and ends (applied after smoothing, the lowest joint
  // dropped 2.1 cm in one frame there).
  for (size_t t = 1; t < l.size(); ++t) EXPECT_LT(std::abs(l[t] - l[t - 1]), 0.01) << "frame " << t;
}

TEST(Grounding, HopsInQuickSuccessionKeepTheirHeight) {
  // Jumping jacks: 3 s of 0.33 s hops 10 cm high with only 2 frames on the floor between them
  // (never a 3-frame contact phase), the whole motion 3 cm too high: each frame is grounded to
  // the lowest point of the surrounding second, which is a landing, so the hops stay 10 cm.
  const double h0 = floor_height();
  auto hop = [](int64_t t) {
    const int64_t k = t % 12;  // 10 frames in the air, 2 on the floor
    return k < 10 ? 0.1 * std::sin(std::numbers::pi * double(k + 1) / 11) : 0.0;
  };
  auto m = standing(
      90, [&](int64_t t) { return h0 + 0.03 + hop(t); }, 0.5 / 30);
  generate::ground_motion(m, 30);
  const auto l = lowest(m);
  for (int64_t t = 15; t < 75; ++t) EXPECT_NEAR(l[t], hop(t), 0.005) << "frame " << t;
}

TEST(Grounding, AChunkSeesOnlyItsBoundedView) {
  // What comes more than lookahead_frames after a chunk (or lookback_frames before it) does not
  // move its offsets: a session can return it once that many frames follow (generate/session.h).
  const double h0 = floor_height();
  const int64_t T = 300;
  auto a = standing(
      T, [&](int64_t t) { return h0 + 0.03 + 0.1 * std::sin(double(t) * 0.3); }, 0.02);
  auto b = a;
  for (int64_t t = 240; t < T; ++t) b.trans[size_t(t)].z += 0.3 * double(t - 239);  // a different future
  for (int64_t t = 0; t < 20; ++t) b.trans[size_t(t)].z -= 0.2;                     // and past
  const generate::GroundingOptions opt;
  ASSERT_EQ(opt.chunk_frames, 10);
  const auto ja = body::forward_kinematics(a.rots, a.trans), jb = body::forward_kinematics(b.rots, b.trans);
  const auto oa = generate::bounded_floor_offsets(ja, 0, 0, T, 30, opt),
             ob = generate::bounded_floor_offsets(jb, 0, 0, T, 30, opt);
  // Chunks 11-17 see frames 20-239 only.
  for (int64_t t = 110; t < 180; ++t) EXPECT_EQ(oa[size_t(t)], ob[size_t(t)]) << t;
  EXPECT_NE(oa[240], ob[240]);
  // Part of the frames, from joints that start later: the same numbers.
  const std::span<const Vec3> later(ja.data() + 100 * body::kNumJoints, ja.size() - 100 * body::kNumJoints);
  const auto part = generate::bounded_floor_offsets(later, 100, 205, 233, 30, opt);
  for (int64_t t = 205; t < 233; ++t) EXPECT_EQ(part[size_t(t - 205)], oa[size_t(t)]) << t;
  EXPECT_THROW(generate::bounded_floor_offsets(later, 100, 150, 160, 30, opt), Error);  // a view before 100
  EXPECT_THROW(generate::bounded_floor_offsets(ja, 0, 10, T + 1, 30, opt), Error);
  // Whole chunks with 60 frames after them are final.
  EXPECT_EQ(generate::final_frames(59, opt), 0);
  EXPECT_EQ(generate::final_frames(70, opt), 10);
  EXPECT_EQ(generate::final_frames(95, opt), 30);
}
