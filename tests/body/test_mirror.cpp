// The left/right mirror of teach/body/mirror.h and the side-word swap of teach/text/mirror_text.h
// (issue 19, the mirroring augmentation).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "teach/body/fk.h"
#include "teach/body/mirror.h"
#include "teach/body/motion.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/core/mat3.h"
#include "teach/core/random.h"
#include "teach/geometry/rotation.h"
#include "teach/text/mirror_text.h"

using namespace teach;
using namespace teach::body;

namespace {

Vec3 reflect(const Vec3& v) { return {-v.x, v.y, v.z}; }  // W (world) or M (body): x -> -x

// The root orientation of a body standing upright in the Z-up world facing +y: body +Y (up) to
// world +z, body +Z (forward) to world +y, body +X (the subject's left) to world -x.
Mat3 standing_facing_y() { return geometry::rotation_z(kPi) * geometry::axis_angle_to_matrix({kPi / 2, 0, 0}); }

// |M off_k - off_mirror(k)|: how far joint k's rest offset is from its partner's reflection.
double offset_asymmetry(int k, const Offsets& off = rest_offsets()) {
  if (k == 0) return 0.0;  // the pelvis offset is compensated exactly by the mirrored translation
  return norm(reflect(off[k]) - off[kMirrorJoints[k]]);
}

// The bound on |p'_j - W p_mirror(j)|: every offset k on j's chain enters the mirrored FK as
// W G (M off_k) where the original has W G off_mirror(k), with G a rotation, so the error is at
// most the sum of the offsets' asymmetries along the chain (rotations keep lengths).
double chain_asymmetry(int j, const Offsets& off = rest_offsets()) {
  double s = 0;
  for (int k = j; k > 0; k = kParents[k]) s += offset_asymmetry(k, off);
  return s;
}

// SMPL's offsets made exactly symmetric (each offset and its partner's reflection averaged; the
// pelvis offset kept, since the mirrored translation is derived from it).
Offsets symmetric_offsets() {
  const Offsets& off = rest_offsets();
  Offsets s = off;
  for (int k = 1; k < kNumJoints; ++k) s[k] = 0.5 * (off[k] + reflect(off[kMirrorJoints[k]]));
  return s;
}

body::Motion random_motion(int64_t T, uint64_t seed) {
  NormalStream rng(seed);
  body::Motion m;
  m.rots.resize(size_t(T) * kNumJoints);
  for (auto& R : m.rots) {
    const double x = rng.next(), y = rng.next(), z = rng.next();
    R = geometry::axis_angle_to_matrix(Vec3{0.8 * x, 0.8 * y, 0.8 * z});
  }
  m.trans.resize(size_t(T));
  for (auto& t : m.trans) {
    const double x = rng.next(), y = rng.next(), z = rng.next();
    t = {3.0 * x, 3.0 * y, 1.0 + 0.1 * z};
  }
  return m;
}

// Every joint of the mirrored motion against W times its partner's position in the original.
void expect_joints_mirrored(const body::Motion& m, const body::Motion& mm, const Offsets& off, double extra_tol) {
  const auto p = forward_kinematics(m.rots, m.trans, off);
  const auto q = forward_kinematics(mm.rots, mm.trans, off);
  for (int64_t t = 0; t < m.frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      const Vec3 want = reflect(p[size_t(t) * kNumJoints + kMirrorJoints[j]]);
      const Vec3 got = q[size_t(t) * kNumJoints + j];
      EXPECT_LE(norm(got - want), chain_asymmetry(j, off) + extra_tol) << "frame " << t << " joint " << kJointNames[j];
    }
}

double wrap(double a) { return std::remainder(a, 2 * kPi); }

}  // namespace

TEST(MirrorJoints, PartnersFromTheNames) {
  EXPECT_EQ(kMirrorJoints[kPelvis], kPelvis);
  EXPECT_EQ(kMirrorJoints[kLeftHip], kRightHip);
  EXPECT_EQ(kMirrorJoints[kRightHip], kLeftHip);
  EXPECT_EQ(kMirrorJoints[kLeftWrist], kRightWrist);
  EXPECT_EQ(kMirrorJoints[kRightCollar], kLeftCollar);
  for (int j : {kSpine1, kSpine2, kSpine3, kNeck, kHead}) EXPECT_EQ(kMirrorJoints[j], j) << kJointNames[j];
  for (int j = 0; j < kNumJoints; ++j) {
    const std::string name(kJointNames[j]), partner(kJointNames[kMirrorJoints[j]]);
    if (name.starts_with("left_"))
      EXPECT_EQ(partner, "right_" + name.substr(5));
    else if (name.starts_with("right_"))
      EXPECT_EQ(partner, "left_" + name.substr(6));
    else
      EXPECT_EQ(partner, name);
  }
}

TEST(Mirror, RestOffsetAsymmetry) {
  // SMPL's neutral rest offsets are close to, not exactly, symmetric: the tolerance of the hand
  // cases below. Printed for the record.
  double worst = 0;
  for (int j = 0; j < kNumJoints; ++j) worst = std::max(worst, offset_asymmetry(j));
  std::printf(
      "rest-offset asymmetry: worst joint %.4f m; chain sums: left/right wrist %.4f / %.4f m, "
      "left/right foot %.4f / %.4f m, head %.4f m\n",
      worst, chain_asymmetry(kLeftWrist), chain_asymmetry(kRightWrist), chain_asymmetry(kLeftFoot),
      chain_asymmetry(kRightFoot), chain_asymmetry(kHead));
  EXPECT_LT(chain_asymmetry(kRightWrist), 0.05);  // a few centimetres, well under an arm's length
  EXPECT_EQ(chain_asymmetry(kLeftWrist), chain_asymmetry(kRightWrist));
  // The symmetrized skeleton is symmetric.
  const Offsets s = symmetric_offsets();
  for (int j = 0; j < kNumJoints; ++j) EXPECT_LT(offset_asymmetry(j, s), 1e-15) << kJointNames[j];
}

// (a) The left arm raised sideways (left_shoulder about the body's forward axis, from hanging
// down to above the shoulder) while the right arm hangs: mirrored, the right arm rises and the
// left one hangs.
TEST(Mirror, LeftArmRaiseBecomesRightArmRaise) {
  const int T = 16;
  const double down = deg_to_rad(70), up = deg_to_rad(80);
  body::Motion m;
  m.rots.assign(size_t(T) * kNumJoints, Mat3::identity());
  m.trans.assign(size_t(T), Vec3{0.3, -0.2, 0.95});
  for (int t = 0; t < T; ++t) {
    Mat3* R = &m.rots[size_t(t) * kNumJoints];
    R[0] = standing_facing_y();
    // +X (the left arm) rotated about +Z (forward) by +angle goes up; the right arm (-X) by
    // +angle goes down.
    R[kLeftShoulder] = axis_rotation(2, -down + (up + down) * t / (T - 1));
    R[kRightShoulder] = axis_rotation(2, down);
  }
  const body::Motion mm = mirror_motion(m);
  ASSERT_EQ(mm.frames(), T);
  ASSERT_EQ(mm.rots.size(), m.rots.size());
  // The raise moved to the right shoulder, as the opposite rotation about the forward axis.
  for (int t = 0; t < T; ++t) {
    const Mat3* R = &m.rots[size_t(t) * kNumJoints];
    const Mat3* Rm = &mm.rots[size_t(t) * kNumJoints];
    const double a = -down + (up + down) * t / (T - 1);
    for (int k = 0; k < 9; ++k) {
      EXPECT_NEAR(Rm[kRightShoulder].m[k], axis_rotation(2, -a).m[k], 1e-15);
      EXPECT_NEAR(Rm[kLeftShoulder].m[k], axis_rotation(2, -down).m[k], 1e-15);
    }
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(Rm[0].m[k], R[0].m[k], 1e-15);  // standing facing +y: its own mirror
  }
  const auto p = forward_kinematics(m.rots, m.trans);
  const auto q = forward_kinematics(mm.rots, mm.trans);
  auto at = [](const std::vector<Vec3>& J, int t, int j) { return J[size_t(t) * kNumJoints + j]; };
  // The rest-offset asymmetry summed along the wrist's chain (spine1, spine2, spine3, collar,
  // shoulder, elbow, wrist): 0.0466 m, printed by RestOffsetAsymmetry.
  const double tol = chain_asymmetry(kRightWrist);
  for (int t = 0; t < T; ++t) {
    EXPECT_LT(norm(at(q, t, kPelvis) - reflect(at(p, t, kPelvis))), 1e-12) << t;  // the translation compensates
    EXPECT_LE(norm(at(q, t, kRightWrist) - reflect(at(p, t, kLeftWrist))), tol) << t;
    EXPECT_LE(norm(at(q, t, kLeftWrist) - reflect(at(p, t, kRightWrist))), tol) << t;
  }
  // First frame: both arms hang; last frame: the original left wrist and the mirrored right
  // wrist are above their shoulders, the other wrists below.
  const int last = T - 1;
  EXPECT_GT(at(p, last, kLeftWrist).z, at(p, last, kLeftShoulder).z + 0.4);
  EXPECT_LT(at(p, last, kRightWrist).z, at(p, last, kRightShoulder).z - 0.4);
  EXPECT_GT(at(q, last, kRightWrist).z, at(q, last, kRightShoulder).z + 0.4);
  EXPECT_LT(at(q, last, kLeftWrist).z, at(q, last, kLeftShoulder).z - 0.4);
  EXPECT_LT(at(q, 0, kRightWrist).z, at(q, 0, kRightShoulder).z - 0.4);
  // Facing +y the subject's right is +x: the mirrored raised wrist is on the +x side.
  EXPECT_GT(at(q, last, kRightWrist).x, at(q, last, kPelvis).x + 0.1);
  EXPECT_LT(at(p, last, kLeftWrist).x, at(p, last, kPelvis).x - 0.1);
}

// (b) Mirroring twice gives the motion back: rotations bit for bit (sign flips and swaps), the
// translation up to rounding.
TEST(Mirror, TwiceIsTheIdentity) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const body::Motion m = random_motion(24, 20260419 + seed);
    const body::Motion twice = mirror_motion(mirror_motion(m));
    ASSERT_EQ(twice.rots.size(), m.rots.size());
    ASSERT_EQ(twice.trans.size(), m.trans.size());
    for (size_t i = 0; i < m.rots.size(); ++i) EXPECT_EQ(twice.rots[i], m.rots[i]) << i;
    for (size_t t = 0; t < m.trans.size(); ++t)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(twice.trans[t][k], m.trans[t][k], 1e-12) << t;
  }
}

// Random motions: every mirrored joint is W times its partner, exactly on a symmetric skeleton
// and within the chain's rest-offset asymmetry on SMPL's; mirrored rotations are rotations.
TEST(Mirror, JointsAreReflectionsOfTheirPartners) {
  const body::Motion m = random_motion(20, 77);
  const body::Motion mm = mirror_motion(m);
  expect_joints_mirrored(m, mm, symmetric_offsets(), 1e-12);
  expect_joints_mirrored(m, mm, rest_offsets(), 1e-12);
  for (const Mat3& R : mm.rots) {
    const Mat3 I = R * R.transpose();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(I(r, c), r == c ? 1.0 : 0.0, 1e-12);
    const double det = R(0, 0) * (R(1, 1) * R(2, 2) - R(1, 2) * R(2, 1)) -
                       R(0, 1) * (R(1, 0) * R(2, 2) - R(1, 2) * R(2, 0)) +
                       R(0, 2) * (R(1, 0) * R(2, 1) - R(1, 1) * R(2, 0));
    EXPECT_NEAR(det, 1.0, 1e-12);
  }
}

// (c) A root turning left (counter-clockwise seen from above, facing +y: toward -x, the subject's
// left) turns right once mirrored: the heading rotates the other way from the same start.
TEST(Mirror, TurningLeftBecomesTurningRight) {
  const int T = 30;
  const double step = deg_to_rad(3);
  body::Motion m;
  m.rots.assign(size_t(T) * kNumJoints, Mat3::identity());
  m.trans.assign(size_t(T), Vec3{0, 0, 0.95});
  for (int t = 0; t < T; ++t) m.rots[size_t(t) * kNumJoints] = geometry::rotation_z(step * t) * standing_facing_y();
  const body::Motion mm = mirror_motion(m);
  const Vec3 forward{0, 0, 1};
  EXPECT_NEAR(geometry::yaw_of_axis(mm.rots[0], forward), kPi / 2, 1e-12);  // still facing +y
  for (int t = 1; t < T; ++t) {
    const double d = wrap(geometry::yaw_of_axis(m.rots[size_t(t) * kNumJoints], forward) -
                          geometry::yaw_of_axis(m.rots[size_t(t - 1) * kNumJoints], forward));
    const double dm = wrap(geometry::yaw_of_axis(mm.rots[size_t(t) * kNumJoints], forward) -
                           geometry::yaw_of_axis(mm.rots[size_t(t - 1) * kNumJoints], forward));
    EXPECT_NEAR(d, step, 1e-9) << t;
    EXPECT_NEAR(dm, -step, 1e-9) << t;
  }
  // After 90 degrees the original faces -x, the mirror +x.
  const Mat3 last = geometry::rotation_z(kPi / 2) * standing_facing_y();
  const Mat3 last_m = mirror_motion(body::Motion{std::vector<Mat3>(kNumJoints, last), {Vec3{}}}).rots[0];
  EXPECT_NEAR((last * forward).x, -1.0, 1e-12);
  EXPECT_NEAR((last_m * forward).x, 1.0, 1e-12);
}

// (c) Walking forward along +y with a lateral drift to +x: the mirror walks the same way forward
// and drifts to -x; the pelvis path is exactly the reflected one.
TEST(Mirror, LateralDriftIsReflected) {
  const int T = 40;
  body::Motion m;
  m.rots.assign(size_t(T) * kNumJoints, Mat3::identity());
  m.trans.resize(size_t(T));
  for (int t = 0; t < T; ++t) {
    Mat3* R = &m.rots[size_t(t) * kNumJoints];
    R[0] = standing_facing_y();
    // A leg swing (the left leg forward when the right goes back) so the sides differ.
    const double swing = 0.4 * std::sin(0.3 * t);
    R[kLeftHip] = axis_rotation(0, -swing);
    R[kRightHip] = axis_rotation(0, swing);
    m.trans[size_t(t)] = {0.5 + 0.01 * t, -1.0 + 0.04 * t, 0.92};
  }
  const body::Motion mm = mirror_motion(m);
  const auto p = forward_kinematics(m.rots, m.trans);
  const auto q = forward_kinematics(mm.rots, mm.trans);
  const Vec3 p0 = p[kPelvis], q0 = q[kPelvis];
  for (int t = 1; t < T; ++t) {
    const Vec3 dp = p[size_t(t) * kNumJoints] - p0, dq = q[size_t(t) * kNumJoints] - q0;
    EXPECT_GT(dp.x, 0.0);
    EXPECT_NEAR(dq.x, -dp.x, 1e-12) << t;  // drifts to -x by as much
    EXPECT_NEAR(dq.y, dp.y, 1e-12) << t;   // the same progress forward
    EXPECT_NEAR(dq.z, dp.z, 1e-12) << t;
    EXPECT_LT(norm(q[size_t(t) * kNumJoints] - reflect(p[size_t(t) * kNumJoints])), 1e-12) << t;
  }
  // The swing moved sides: the mirrored right hip carries the original left hip's rotation
  // (reflected), so the mirrored right foot is where the original left foot is, reflected.
  expect_joints_mirrored(m, mm, rest_offsets(), 1e-12);
  for (int t = 0; t < T; ++t)
    EXPECT_EQ(mm.rots[size_t(t) * kNumJoints + kRightHip], mirror_rotation(m.rots[size_t(t) * kNumJoints + kLeftHip]));
}

TEST(Mirror, EmptyAndMalformedMotions) {
  const body::Motion empty = mirror_motion(body::Motion{});
  EXPECT_EQ(empty.frames(), 0);
  EXPECT_TRUE(empty.rots.empty());
  body::Motion bad;
  bad.trans.assign(2, Vec3{});
  bad.rots.assign(kNumJoints, Mat3::identity());  // one frame of rotations for two frames
  EXPECT_THROW(mirror_motion(bad), Error);
}

// (d) The side words of the text.
TEST(MirrorText, SwapsLeftAndRight) {
  using text::mirror_text;
  EXPECT_EQ(mirror_text("raise left arm"), "raise right arm");
  EXPECT_EQ(mirror_text("Left leg over right"), "Right leg over left");
  EXPECT_EQ(mirror_text("LEFT hand, RIGHT foot"), "RIGHT hand, LEFT foot");
  EXPECT_EQ(mirror_text("turn right then left."), "turn left then right.");
  EXPECT_EQ(mirror_text("kick with the left-foot"), "kick with the right-foot");
  EXPECT_EQ(mirror_text("left-handed wave"), "right-handed wave");
  EXPECT_EQ(mirror_text("step left/right"), "step right/left");
  EXPECT_EQ(mirror_text("right"), "left");
}

TEST(MirrorText, LeavesOtherTextsAlone) {
  using text::has_side_words;
  using text::mirror_text;
  for (const std::string s :
       {"walk", "leftover", "righteous jump", "lefthand wave", "", "walk (mirrored)", "bright light", "café left"}) {
    if (s == "café left") {
      EXPECT_EQ(mirror_text(s), "café right");  // multi-byte letters are parts of words
      EXPECT_TRUE(has_side_words(s));
      continue;
    }
    EXPECT_EQ(mirror_text(s), s);
    EXPECT_FALSE(has_side_words(s)) << s;
  }
  EXPECT_TRUE(has_side_words("Left leg"));
  EXPECT_EQ(mirror_text(mirror_text("Left leg over right, LEFT")), "Left leg over right, LEFT");
  EXPECT_EQ(mirror_text("léft"), "léft");  // not the ASCII word
}
