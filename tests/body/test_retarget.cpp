// Retargeting BVH rigs onto the SMPL body (teach/body/retarget.h).
//
// The golden tests write the SMPL skeleton itself as a BVH (Y up, centimetres, Z X Y Euler
// channels, End Sites on the leaves) from known smooth SMPL motion in teach's Z-up world and
// check that retargeting gives back the joint positions of that motion. The corpus test runs
// one reference clip per rig of ../shared/data/mocap (rigs.md names it) with data/rigs/*.json.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "arrays.h"
#include "teach/body/fk.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/core/mat3.h"
#include "teach/data/amass.h"
#include "teach/formats/bvh.h"
#include "teach/geometry/rotation.h"
#include "teach/prepare/retarget.h"
#include "test_util.h"

using namespace teach;
using namespace teach::body;
using namespace teach::prepare;
using namespace teach::formats;

namespace {

constexpr double kTwoPi = 2 * 3.14159265358979323846;

const Mat3 kYupToZupM{{kYupToZup[0][0], kYupToZup[0][1], kYupToZup[0][2], kYupToZup[1][0], kYupToZup[1][1],
                       kYupToZup[1][2], kYupToZup[2][0], kYupToZup[2][1], kYupToZup[2][2]}};

// Smooth motion sampled at `times` (seconds): every joint turns by one sinusoid of up
// to 0.35 rad per axis-angle component at 0.2..0.8 Hz (random, fixed seed), the root walks
// forward at 0.6 m/s while swaying and bobbing. Moderate enough that no joint moves faster
// than the 15 m/s glitch threshold. The result is in teach's Z-up world: global root + local
// rotations, root translation.
//
// Without `bend_spine`, spine1 and spine2 keep their rest rotation: retarget_bvh orients the
// pelvis by the hip line and the pelvis->spine3 direction, which is rigid with the pelvis only
// then; the round trip is exact for that motion (RetargetRoundTrip.SpineBendTiltsThePelvis
// measures what a bent lower spine costs).
body::Motion smooth_motion(const std::vector<double>& times, bool bend_spine = false, uint64_t seed = 7) {
  std::mt19937_64 rng(seed);
  using Table = std::array<std::array<double, 3>, kNumJoints>;
  auto uniform = [&] {
    Table u{};
    for (int j = 0; j < kNumJoints; ++j)
      for (int k = 0; k < 3; ++k) u[j][k] = double(rng() >> 11) * 0x1.0p-53;  // [0, 1)
    return u;
  };
  // Drawn in this order (amp, freq, phase), each joint-major.
  const Table amp = uniform(), freq = uniform(), phase = uniform();
  body::Motion m;
  m.rots.resize(times.size() * kNumJoints);
  m.trans.resize(times.size());
  for (size_t f = 0; f < times.size(); ++f) {
    const double t = times[f];
    for (int j = 0; j < kNumJoints; ++j) {
      Vec3 aa{};
      if (bend_spine || (j != kSpine1 && j != kSpine2))
        for (int k = 0; k < 3; ++k)
          aa[k] = ((amp[j][k] * 2 - 1) * 0.35) * std::sin(kTwoPi * (freq[j][k] * 0.6 + 0.2) * t + phase[j][k] * kTwoPi);
      m.rots[f * kNumJoints + j] = geometry::axis_angle_to_matrix(aa);
    }
    // The root stands the Y-up body up in the Z-up world, as AMASS orientations do.
    m.rots[f * kNumJoints] = kYupToZupM * m.rots[f * kNumJoints];
    m.trans[f] = {0.6 * t, 0.3 * std::sin(0.8 * t), 0.95 + 0.05 * std::sin(kTwoPi * 0.7 * t)};
  }
  return m;
}

std::vector<double> frame_times(int64_t frames, double fps) {
  std::vector<double> t(static_cast<size_t>(frames));
  for (int64_t i = 0; i < frames; ++i) t[size_t(i)] = double(i) / fps;
  return t;
}

body::Motion motion_at_fps(int64_t frames, double fps, bool bend_spine = false) {
  return smooth_motion(frame_times(frames, fps), bend_spine);
}

std::vector<Vec3> fk(const body::Motion& m) { return forward_kinematics(m.rots, m.trans); }

int64_t num_frames(const std::vector<Vec3>& joints) { return int64_t(joints.size() / kNumJoints); }

// Frame f of a frames x 22 array of joints.
std::vector<Vec3> frame(const std::vector<Vec3>& J, int64_t f) {
  return std::vector<Vec3>(J.begin() + f * kNumJoints, J.begin() + (f + 1) * kNumJoints);
}

// Largest coordinate difference of two joint arrays (infinity when the sizes differ).
double max_abs_diff(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return test::max_abs_diff(test::flat(a), test::flat(b));
}

// Largest joint distance of frame f of A from frame g of B.
double frame_dist(const std::vector<Vec3>& A, int64_t f, const std::vector<Vec3>& B, int64_t g) {
  double m = 0;
  for (int j = 0; j < kNumJoints; ++j) m = std::max(m, norm(A[f * kNumJoints + j] - B[g * kNumJoints + j]));
  return m;
}

// Largest joint distance over all frames (infinity when the sizes differ).
double max_dist(const std::vector<Vec3>& A, const std::vector<Vec3>& B) {
  if (A.size() != B.size()) return INFINITY;
  double m = 0;
  for (size_t i = 0; i < A.size(); ++i) m = std::max(m, norm(A[i] - B[i]));
  return m;
}

template <class V>
bool all_finite(const V& values) {
  for (double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

// Euler angles (degrees) with R = Rz(z) Rx(x) Ry(y), the channel order "Zrotation Xrotation
// Yrotation"; returned in that order. Moderate rotations keep x away from +-90 degrees.
std::array<double, 3> zxy_degrees(const Mat3& R) {
  const double x = std::asin(std::clamp(R(2, 1), -1.0, 1.0));
  const double z = std::atan2(-R(0, 1), R(1, 1));
  const double y = std::atan2(-R(2, 0), R(2, 2));
  const double k = 180.0 / kPi;
  return {z * k, x * k, y * k};
}

// The SMPL joints in depth-first order (a parent before its children, siblings by index).
std::vector<int> dfs_order() {
  std::vector<int> order;
  std::function<void(int)> visit = [&](int j) {
    order.push_back(j);
    for (int c = 0; c < kNumJoints; ++c)
      if (kParents[c] == j) visit(c);
  };
  visit(0);
  return order;
}

struct BvhOptions {
  double fps = 30;
  double frame_time = 0;           // 0: 1 / fps
  double offset_scale = 100;       // metres -> file units (centimetres)
  bool position_channels = false;  // left_wrist and left_knee get Xposition Yposition Zposition too
};

// The SMPL skeleton as a Y-up BVH playing `m`. The root has no OFFSET; its position channels
// hold the pelvis (trans + offset[0]) turned into the Y-up world.
formats::Bvh smpl_bvh(const body::Motion& m, const BvhOptions& opt) {
  using C = formats::BvhChannel;
  const auto order = dfs_order();
  std::array<int, kNumJoints> file_index{};
  for (int i = 0; i < kNumJoints; ++i) file_index[order[i]] = i;
  formats::Bvh bvh;
  bvh.source = "smpl-test";
  bvh.frame_time = opt.frame_time > 0 ? opt.frame_time : 1.0 / opt.fps;
  bvh.frames = m.frames();
  for (int j : order) {
    formats::BvhJoint bj;
    bj.name = std::string(kJointNames[j]);
    bj.parent = kParents[j] < 0 ? -1 : file_index[kParents[j]];
    if (j != 0) {
      const auto& o = kRestOffsets[j];
      bj.offset = Vec3{o[0] * opt.offset_scale, o[1] * opt.offset_scale, o[2] * opt.offset_scale};
    }
    const bool moved = opt.position_channels && (j == kLeftWrist || j == kLeftKnee);
    if (j == 0 || moved) bj.channels = {C::Xposition, C::Yposition, C::Zposition};
    for (auto c : {C::Zrotation, C::Xrotation, C::Yrotation}) bj.channels.push_back(c);
    bool leaf = true;
    for (int c = 0; c < kNumJoints; ++c) leaf = leaf && kParents[c] != j;
    if (leaf) {
      const double s = opt.offset_scale / 100;
      if (j == kHead)
        bj.end_site = Vec3{0, 12 * s, 2 * s};
      else if (j == kLeftFoot || j == kRightFoot)
        bj.end_site = Vec3{0, -3 * s, 6 * s};
      else
        bj.end_site = Vec3{(j == kLeftWrist ? 9 : -9) * s, 0, 0};
    }
    bvh.joints.push_back(bj);
  }
  const Mat3 to_yup = Mat3{{kZupToYup[0][0], kZupToYup[0][1], kZupToYup[0][2], kZupToYup[1][0], kZupToYup[1][1],
                            kZupToYup[1][2], kZupToYup[2][0], kZupToYup[2][1], kZupToYup[2][2]}};
  const Vec3 off0{kRestOffsets[0][0], kRestOffsets[0][1], kRestOffsets[0][2]};
  for (int64_t f = 0; f < bvh.frames; ++f) {
    for (int j : order) {
      Mat3 R = m.rots[size_t(f * kNumJoints + j)];
      if (j == 0) {
        const Vec3 tr = m.trans[size_t(f)];
        const Vec3 p = opt.offset_scale * (to_yup * (tr + off0));
        bvh.motion.insert(bvh.motion.end(), {p.x, p.y, p.z});
        R = to_yup * R;
      } else if (opt.position_channels && (j == kLeftWrist || j == kLeftKnee)) {
        bvh.motion.insert(bvh.motion.end(), {0.0, 0.0, 0.0});
      }
      const auto e = zxy_degrees(R);
      bvh.motion.insert(bvh.motion.end(), e.begin(), e.end());
    }
  }
  return bvh;
}

// The identity map: every SMPL joint is the BVH joint of its own name.
std::string identity_map_json(const std::string& up_axis = "\"detect\"", const std::string& unit = "\"detect\"",
                              const std::map<std::string, std::string>& overrides = {},
                              const std::set<std::string>& drop = {}) {
  std::string s = "{\"rig\": \"smpl\", \"description\": \"the SMPL skeleton\", \"up_axis\": " + up_axis +
                  ", \"unit_scale\": " + unit + ", \"joints\": {";
  bool first = true;
  for (auto name : kJointNames) {
    const std::string n(name);
    if (drop.count(n)) continue;
    s += (first ? "" : ", ") + ("\"" + n + "\": ") + (overrides.count(n) ? overrides.at(n) : "\"" + n + "\"");
    first = false;
  }
  return s + "}}";
}

// Largest |R R^T - I| entry or |det R - 1| over the rotations.
double max_orthonormality_error(const std::vector<Mat3>& rots) {
  double err = 0;
  for (const auto& R : rots) {
    const Mat3 P = R * R.transpose();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) err = std::max(err, std::abs(P(r, c) - (r == c ? 1.0 : 0.0)));
    const double det = R(0, 0) * (R(1, 1) * R(2, 2) - R(1, 2) * R(2, 1)) -
                       R(0, 1) * (R(1, 0) * R(2, 2) - R(1, 2) * R(2, 0)) +
                       R(0, 2) * (R(1, 0) * R(2, 1) - R(1, 1) * R(2, 0));
    err = std::max(err, std::abs(det - 1));
  }
  return err;
}

// Checks a one-line teach::Error whose message contains `substr`.
template <class F>
void expect_error(F&& f, const std::string& substr) {
  try {
    f();
    ADD_FAILURE() << "no teach::Error; expected one containing '" << substr << "'";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(substr), std::string::npos) << "message: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "not one line: " << msg;
  }
}

// Round trip of `frames` at `fps` through the BVH text (format_bvh -> parse_bvh).
struct RoundTrip {
  body::Motion motion;
  std::vector<Vec3> expected;  // T_out x 22: FK of the motion at the kept frames, Z up
  RetargetResult result;
};

RoundTrip round_trip(int64_t frames, double fps, const std::string& up, const std::string& unit, double frame_time = 0,
                     bool bend_spine = false) {
  RoundTrip rt;
  rt.motion = motion_at_fps(frames, fps, bend_spine);
  BvhOptions bo;
  bo.fps = fps;
  bo.frame_time = frame_time;
  const auto bvh = formats::parse_bvh(formats::format_bvh(smpl_bvh(rt.motion, bo)), "smpl.bvh");
  const auto map = parse_rig_map(identity_map_json(up, unit), "smpl.json");
  rt.result = retarget_bvh(bvh, map);
  const auto J = fk(rt.motion);
  for (int64_t f : data::resample_indices(frames, fps, 30)) {
    const auto jf = frame(J, f);
    rt.expected.insert(rt.expected.end(), jf.begin(), jf.end());
  }
  return rt;
}

void expect_exact_round_trip(const RoundTrip& rt, double pos_tol) {
  const auto& r = rt.result;
  const auto& q = r.quality;
  ASSERT_EQ(r.joints.size(), rt.expected.size());
  const double pos_err = max_abs_diff(r.joints, rt.expected);
  std::printf(
      "[round trip] %lld frames: max joint position error %.3g m, bone %.3g deg (max %.3g), torso %.3g deg, "
      "root %.3g m, foot %.3g m, joints %.3g m, floor shift %.3g m, scale %.12f\n",
      static_cast<long long>(num_frames(r.joints)), pos_err, q.bone_mean_deg, q.bone_max_deg, q.torso_mean_deg,
      q.root_error_m, q.foot_height_error_m, q.joint_error_m, q.floor_shift_m, q.scale);
  // The BVH text has 6 decimals (1e-6 cm, 1e-6 degree): the round trip is exact to ~1e-7 m.
  EXPECT_LT(pos_err, pos_tol);
  EXPECT_LT(q.bone_mean_deg, 1e-4);
  EXPECT_LT(q.bone_max_deg, 1e-3);
  EXPECT_LT(q.torso_mean_deg, 1e-4);
  EXPECT_LT(q.root_error_m, 1e-6);
  EXPECT_LT(q.foot_height_error_m, 1e-6);
  EXPECT_LT(q.joint_error_m, 1e-6);
  EXPECT_LT(std::abs(q.floor_shift_m), 1e-6);
  EXPECT_NEAR(q.scale, 1.0, 1e-6);
  EXPECT_EQ(q.glitch_frames_repaired, 0);
  EXPECT_EQ(r.fps, 30);
  // The result is self-consistent: its joints are the FK of its rotations and translation.
  ASSERT_EQ(r.motion.frames(), num_frames(r.joints));
  ASSERT_EQ(r.motion.rots.size(), r.joints.size());
  EXPECT_LT(max_abs_diff(fk(r.motion), r.joints), 1e-9);
  EXPECT_LT(max_orthonormality_error(r.motion.rots), 1e-9);
}

}  // namespace

TEST(RetargetRoundTrip, EulerHelperInvertsZxy) {
  // The test's own Euler decomposition, against mat3.h's euler_matrix (BVH channel order).
  const Mat3 R = geometry::axis_angle_to_matrix(Vec3{0.3, -0.5, 0.4});
  const auto e = zxy_degrees(R);
  const std::array<int, 3> axes = {2, 0, 1};
  const std::array<double, 3> rad = {deg_to_rad(e[0]), deg_to_rad(e[1]), deg_to_rad(e[2])};
  const Mat3 back = euler_matrix(axes, rad), want = R;
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(back.m[k], want.m[k], 1e-12);
}

TEST(RetargetRoundTrip, SmplBvhAt120FpsGivesBackTheJointPositions) {
  // 2 s at 120 fps: resampled to 60 frames; unit and up axis detected.
  const auto rt = round_trip(240, 120, "\"detect\"", "\"detect\"");
  EXPECT_EQ(num_frames(rt.result.joints), 60);
  EXPECT_EQ(rt.result.quality.unit_scale, 0.01);
  EXPECT_EQ(rt.result.quality.up_axis, 'Y');
  expect_exact_round_trip(rt, 1e-6);
}

TEST(RetargetRoundTrip, SmplBvhAt30FpsMatchesFrameForFrame) {
  const auto rt = round_trip(45, 30, "\"Y\"", "0.01");
  EXPECT_EQ(num_frames(rt.result.joints), 45);
  EXPECT_EQ(rt.result.quality.unit_scale, 0.01);
  EXPECT_EQ(rt.result.quality.up_axis, 'Y');
  expect_exact_round_trip(rt, 1e-6);
}

TEST(RetargetRoundTrip, RoundedFrameTimeKeepsEveryFrame) {
  // "Frame Time: 0.033333333" (as the DeepMimic files write 30 fps) is 30 fps, not
  // 30.0000003 fps: no frame may be dropped by resampling.
  auto motion = motion_at_fps(39, 30);
  BvhOptions bo;
  bo.frame_time = 0.033333333;
  const auto bvh = formats::parse_bvh(formats::format_bvh(smpl_bvh(motion, bo)), "smpl.bvh");
  const auto r = retarget_bvh(bvh, parse_rig_map(identity_map_json(), "smpl.json"));
  ASSERT_EQ(num_frames(r.joints), 39);
  EXPECT_LT(max_abs_diff(r.joints, fk(motion)), 1e-6);
}

TEST(RetargetRoundTrip, SpineBendTiltsThePelvis) {
  // With spine1/spine2 bent too, the pelvis (oriented by the hip line and pelvis->spine3)
  // takes up part of the bend: every articulated bone still points exactly along the
  // source's, the hip centre and feet are exact, but the rigid torso bones tilt by a few
  // degrees and joints move by up to a few centimetres. This pins the size of that known
  // approximation.
  const auto rt = round_trip(45, 30, "\"Y\"", "0.01", 0, true);
  const auto& q = rt.result.quality;
  const double pos_err = max_dist(rt.result.joints, rt.expected);
  std::printf("[spine bend] max joint position error %.3g m, torso %.3g deg, bone %.3g deg, root %.3g m\n", pos_err,
              q.torso_mean_deg, q.bone_mean_deg, q.root_error_m);
  EXPECT_LT(q.bone_max_deg, 1e-3);
  EXPECT_LT(q.root_error_m, 1e-6);
  EXPECT_LT(q.foot_height_error_m, 1e-6);
  EXPECT_GT(q.torso_mean_deg, 0.5);  // the approximation is really exercised
  EXPECT_LT(q.torso_mean_deg, 5.0);
  EXPECT_LT(pos_err, 0.05);
}

TEST(RetargetRoundTrip, UnitAndUpAxisDetection) {
  auto motion = motion_at_fps(20, 30);
  const auto map = parse_rig_map(identity_map_json(), "smpl.json");
  EXPECT_EQ(map.up_axis, 0);  // "detect"
  EXPECT_EQ(map.unit_scale, 0);
  BvhOptions bo;
  EXPECT_EQ(detect_unit_scale(smpl_bvh(motion, bo), map), 0.01);
  EXPECT_EQ(detect_up_axis(smpl_bvh(motion, bo), map), 'Y');
  bo.offset_scale = 1;  // metres
  EXPECT_EQ(detect_unit_scale(smpl_bvh(motion, bo), map), 1.0);
  bo.offset_scale = 1000;  // millimetres
  EXPECT_EQ(detect_unit_scale(smpl_bvh(motion, bo), map), 0.001);
  bo.offset_scale = 300;  // a body 3 m tall in "metres" or 3 cm in "cm": no unit fits
  expect_error([&] { detect_unit_scale(smpl_bvh(motion, bo), map); }, "no known unit fits");
}

TEST(RetargetGlitch, OneFrameSpikesAreRepaired) {
  // 2 s at 30 fps. One-frame spikes of 1 m: the whole body up at frame 15 (root channels), the
  // left knee (and so the shin and foot below it) sideways at frame 30, the left wrist
  // across its forearm at frame 45 (its own position channels).
  const int64_t T = 60;
  const std::array<int64_t, 3> spikes = {15, 30, 45};
  auto motion = motion_at_fps(T, 30);
  BvhOptions bo;
  bo.position_channels = true;
  const auto clean = smpl_bvh(motion, bo);
  auto bvh = clean;
  const int nch = bvh.num_channels();
  auto column = [&](const std::string& joint, int axis) {
    int c = 0;
    for (const auto& j : bvh.joints) {
      if (j.name == joint) return c + axis;
      c += static_cast<int>(j.channels.size());
    }
    ADD_FAILURE() << "no joint " << joint;
    return 0;
  };
  bvh.motion[spikes[0] * nch + column("pelvis", 1)] += 100;      // Yposition: up, in cm
  bvh.motion[spikes[1] * nch + column("left_knee", 0)] += 100;   // Xposition: sideways
  bvh.motion[spikes[2] * nch + column("left_wrist", 1)] += 100;  // Yposition: across the forearm
  bvh = formats::parse_bvh(formats::format_bvh(bvh), "spike.bvh");
  const auto map = parse_rig_map(identity_map_json("\"Y\"", "0.01"), "smpl.json");
  const auto want = fk(motion);
  const auto ref = retarget_bvh(clean, map);
  ASSERT_LT(max_abs_diff(ref.joints, want), 1e-6);
  auto frame_err = [&](const std::vector<Vec3>& J, int64_t f) { return frame_dist(J, f, want, f); };

  // Without repair every spike reaches the output.
  RetargetOptions off;
  off.max_glitch_frames = 0;
  const auto raw = retarget_bvh(bvh, map, off);
  EXPECT_EQ(raw.quality.glitch_frames_repaired, 0);
  for (int64_t f : spikes) EXPECT_GT(frame_err(raw.joints, f), 0.2) << "frame " << f;

  const auto r = retarget_bvh(bvh, map);
  EXPECT_EQ(r.quality.glitch_frames_repaired, 3);
  ASSERT_EQ(num_frames(r.joints), T);
  // The repaired frames are interpolations whose feet IK places a few mm off the source's,
  // which can move the floor rule (a low quantile of the lowest foot over time) a little;
  // the other frames are compared up to that vertical shift.
  const double floor_change = r.quality.floor_shift_m - ref.quality.floor_shift_m;
  EXPECT_LT(std::abs(floor_change), 0.005);
  auto shifted = r.joints;
  for (auto& p : shifted) p.z -= floor_change;
  double spike_err = 0, others_err = 0;
  for (int64_t f = 0; f < T; ++f) {
    const bool spiked = std::find(spikes.begin(), spikes.end(), f) != spikes.end();
    if (spiked)
      spike_err = std::max(spike_err, frame_err(r.joints, f));
    else
      others_err = std::max(others_err, frame_err(shifted, f));
  }
  std::printf(
      "[glitch] spiked frames off by %.3g / %.3g / %.3g m without repair; repaired: %.3g m; other frames %.3g m "
      "(after a floor change of %.3g m; scale %.9f)\n",
      frame_err(raw.joints, spikes[0]), frame_err(raw.joints, spikes[1]), frame_err(raw.joints, spikes[2]), spike_err,
      others_err, floor_change, r.quality.scale);
  EXPECT_LT(spike_err, 0.02);  // interpolated between the frames either side
  // Nothing else is touched, but for the leg-length scale: the repaired knee is a few mm off
  // its true place in one frame, which moves the mean leg length (and so the scale) a little.
  EXPECT_LT(others_err, 1e-4);
  // No output joint moves faster than the glitch threshold any more.
  double max_speed = 0;
  for (int64_t f = 1; f < T; ++f) max_speed = std::max(max_speed, frame_dist(r.joints, f, r.joints, f - 1) * 30);
  EXPECT_LT(max_speed, 15);
}

TEST(RetargetUpsample, SixteenFpsGivesThirtyWithInterpolatedFrames) {
  // 33 frames at 16 fps (2 s) -> floor(32 / 16 * 30) + 1 = 61 frames at 30 fps.
  const int64_t F = 33;
  auto motion = motion_at_fps(F, 16);
  BvhOptions bo;
  bo.fps = 16;
  const auto bvh = formats::parse_bvh(formats::format_bvh(smpl_bvh(motion, bo)), "slow.bvh");
  const auto map = parse_rig_map(identity_map_json(), "smpl.json");
  const auto r = retarget_bvh(bvh, map);
  ASSERT_EQ(num_frames(r.joints), 61);
  EXPECT_EQ(r.fps, 30);
  const auto src = fk(motion);
  // Output frame k is time k / 30: the smooth motion there, within the error of linear
  // interpolation at 16 fps (a few millimetres).
  const auto at30 = smooth_motion(frame_times(61, 30));
  const auto truth = fk(at30);
  const double interp_err = max_dist(r.joints, truth);
  double on_grid_err = 0, min_gap = 1e9;
  for (int64_t k = 0; k < 61; ++k) {
    if (k % 15 == 0) {  // k / 30 s is source frame 8k/15
      on_grid_err = std::max(on_grid_err, max_abs_diff(frame(r.joints, k), frame(src, k * 16 / 30)));
    } else {  // strictly between two source frames: matches neither
      const int64_t lo = k * 16 / 30;
      min_gap = std::min({min_gap, max_abs_diff(frame(r.joints, k), frame(src, lo)),
                          max_abs_diff(frame(r.joints, k), frame(src, lo + 1))});
    }
  }
  std::printf(
      "[upsample] 61 frames: source frames matched to %.3g m, in-between frames within %.3g m of the motion, "
      "at least %.3g m from either neighbour\n",
      on_grid_err, interp_err, min_gap);
  EXPECT_LT(on_grid_err, 1e-6);
  EXPECT_LT(interp_err, 0.01);
  EXPECT_GT(min_gap, 1e-3);
  // Under 0.5 s of source cannot be upsampled.
  auto short_motion = motion_at_fps(7, 16);
  const auto short_bvh = smpl_bvh(short_motion, bo);
  expect_error([&] { retarget_bvh(short_bvh, map); }, "clip too short");
}

TEST(RetargetCorpus, ReferenceClipPerRig) {
  // rigs.md: one "## `rig`" section per rig, naming its "reference file `...`".
  std::vector<std::pair<std::string, std::string>> refs;
  {
    std::istringstream in(test::read_text(test::shared_path("data/mocap/rigs.md")));
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("## `", 0) == 0) {
        refs.push_back({line.substr(4, line.find('`', 4) - 4), ""});
      } else if (const auto p = line.find("reference file `"); p != std::string::npos && !refs.empty()) {
        const auto b = p + 16;
        refs.back().second = line.substr(b, line.find('`', b) - b);
      }
    }
  }
  // labels.tsv: the rig, fps and frame count of every file.
  struct Label {
    std::string rig;
    double fps = 0;
    int64_t frames = 0;
  };
  std::map<std::string, Label> labels;
  {
    std::istringstream in(test::read_text(test::shared_path("data/mocap/labels.tsv")));
    std::string line;
    std::getline(in, line);
    auto split = [](const std::string& s) {
      std::vector<std::string> v;
      std::stringstream ss(s);
      std::string f;
      while (std::getline(ss, f, '\t')) v.push_back(f);
      return v;
    };
    const auto head = split(line);
    auto col = [&](const std::string& n) {
      const auto it = std::find(head.begin(), head.end(), n);
      EXPECT_NE(it, head.end()) << "labels.tsv has no column " << n;
      return static_cast<size_t>(it - head.begin());
    };
    const size_t cf = col("file"), cr = col("rig"), cfps = col("fps"), cn = col("frames");
    while (std::getline(in, line)) {
      const auto v = split(line);
      if (v.size() <= std::max({cf, cr, cfps, cn})) continue;
      labels[v[cf]] = {v[cr], std::stod(v[cfps]), std::stoll(v[cn])};
    }
  }
  std::set<std::string> map_files;
  for (const auto& e : std::filesystem::directory_iterator(test::source_path("data/rigs")))
    if (e.path().extension() == ".json") map_files.insert(e.path().stem().string());
  std::set<std::string> ref_rigs;
  for (const auto& [rig, file] : refs) ref_rigs.insert(rig);
  // The rigs of ../mocap_extra and ../mocap_more have no section here (test_retarget_rigs.cpp tests them).
  for (const char* extra :
       {"keijiro_unity_neo", "animdrawings_fair1", "animdrawings_cmu1", "cmu_asf_m", "cmu_c2s", "reactidle_blender"})
    ref_rigs.insert(extra);
  EXPECT_EQ(ref_rigs, map_files) << "every rig of the three corpora has a map in data/rigs and no other";
  ASSERT_EQ(refs.size(), 8u);

  for (const auto& [rig, file] : refs) {
    SCOPED_TRACE(rig + ": " + file);
    ASSERT_FALSE(file.empty());
    ASSERT_TRUE(labels.count(file)) << "not in labels.tsv";
    const auto& lab = labels.at(file);
    EXPECT_EQ(lab.rig, rig);
    const auto map = load_rig_map(test::source_path("data/rigs/" + lab.rig + ".json"));
    const auto bvh = formats::load_bvh(test::shared_path("data/mocap/" + file));
    ASSERT_EQ(bvh.frames, lab.frames);
    const auto r = retarget_bvh(bvh, map);
    const auto& q = r.quality;
    std::printf(
        "[corpus] %-21s %-40s %4lld frames  bone %.3g deg (max %.3g)  torso %.2f deg  root %.4f m  "
        "foot %.4f m  floor %+.4f m  joints %.3f m  scale %.3f  glitches %d\n",
        rig.c_str(), file.c_str(), static_cast<long long>(num_frames(r.joints)), q.bone_mean_deg, q.bone_max_deg,
        q.torso_mean_deg, q.root_error_m, q.foot_height_error_m, q.floor_shift_m, q.joint_error_m, q.scale,
        q.glitch_frames_repaired);
    // 30 fps at the clip's true rate (labels.tsv), the AMASS rule for downsampling.
    const int64_t want_frames =
        lab.fps == 30 ? lab.frames : static_cast<int64_t>(data::resample_indices(lab.frames, lab.fps).size());
    EXPECT_EQ(num_frames(r.joints), want_frames);
    ASSERT_EQ(r.motion.frames(), want_frames);
    ASSERT_EQ(r.motion.rots.size(), r.joints.size());
    EXPECT_LT(q.bone_mean_deg, 5.0);
    EXPECT_LT(q.root_error_m, 0.03);
    EXPECT_LT(q.foot_height_error_m, 0.05);
    EXPECT_GT(q.scale, 0.5);
    EXPECT_LT(q.scale, 2.0);
    EXPECT_TRUE(all_finite(test::flat(r.motion.rots)));
    EXPECT_TRUE(all_finite(test::flat(r.motion.trans)));
    EXPECT_TRUE(all_finite(test::flat(r.joints)));
    EXPECT_LT(max_orthonormality_error(r.motion.rots), 1e-9);
    EXPECT_LT(max_abs_diff(fk(r.motion), r.joints), 1e-9);
    // Every mapped bone is reported; the articulated ones point along the source's.
    EXPECT_FALSE(q.bones.empty());
    for (const auto& b : q.bones) EXPECT_TRUE(std::isfinite(b.mean_deg) && std::isfinite(b.max_deg)) << b.bone;
  }
}

TEST(RetargetRigMap, ParseErrors) {
  expect_error([] { parse_rig_map("{\"joints\": {", "bad.json"); }, "rig map bad.json: invalid JSON");
  expect_error([] { parse_rig_map("[1, 2]", "bad.json"); }, "expected a JSON object");
  expect_error([] { parse_rig_map("{\"rig\": \"x\"}", "bad.json"); }, "missing the \"joints\" object");
  expect_error(
      [] {
        auto j = identity_map_json("\"Y\"", "0.01");
        j.insert(j.size() - 2, ", \"nose\": \"head\"");
        parse_rig_map(j, "bad.json");
      },
      "rig map bad.json: 'nose' is not an SMPL body joint");
  expect_error([] { parse_rig_map(identity_map_json("\"Y\"", "0.01", {}, {"left_knee"}), "bad.json"); },
               "left_knee must be mapped");
  expect_error(
      [] {
        parse_rig_map(identity_map_json("\"Y\"", "0.01", {{"right_elbow", "null"}}), "bad.json");
      },
      "right_elbow must be mapped");
  expect_error(
      [] {
        parse_rig_map(identity_map_json("\"Y\"", "0.01", {{"head", "[]"}}), "bad.json");
      },
      "head must be mapped");
  expect_error(
      [] {
        parse_rig_map(identity_map_json("\"Y\"", "0.01", {{"head", "\"\""}}), "bad.json");
      },
      "joints.head: expected a joint name");
  expect_error(
      [] {
        parse_rig_map(identity_map_json("\"Y\"", "0.01", {{"head", "3"}}), "bad.json");
      },
      "joints.head: expected a joint name");
  expect_error([] { parse_rig_map(identity_map_json("\"X\""), "bad.json"); },
               "up_axis must be \"Y\", \"Z\" or \"detect\", got \"X\"");
  expect_error([] { parse_rig_map(identity_map_json("1"), "bad.json"); }, "up_axis must be");
  expect_error([] { parse_rig_map(identity_map_json("\"Y\"", "-1"), "bad.json"); },
               "unit_scale must be a positive number or \"detect\"");
  expect_error([] { parse_rig_map(identity_map_json("\"Y\"", "0"), "bad.json"); }, "unit_scale must be");
  expect_error([] { parse_rig_map(identity_map_json("\"Y\"", "\"cm\""), "bad.json"); }, "unit_scale must be");
  // Optional joints may be null or absent; arrays average several points.
  const auto m = parse_rig_map(
      identity_map_json("\"Z\"", "1", {{"spine1", "null"}, {"neck", "[\"neck\", \"End Site of head\"]"}}, {"spine2"}),
      "ok.json");
  EXPECT_TRUE(m.points[kSpine1].empty());
  EXPECT_TRUE(m.points[kSpine2].empty());
  ASSERT_EQ(m.points[kNeck].size(), 2u);
  EXPECT_EQ(m.points[kNeck][1].joint, "head");
  EXPECT_TRUE(m.points[kNeck][1].end_site);
  EXPECT_EQ(m.up_axis, 'Z');
  EXPECT_EQ(m.unit_scale, 1.0);
  expect_error([] { load_rig_map("/nonexistent/rig.json"); },
               "rig map /nonexistent/rig.json: cannot open (No such file or directory)");
}

TEST(RetargetRigMap, MapAgainstTheBvh) {
  auto motion = motion_at_fps(20, 30);
  const auto bvh = smpl_bvh(motion, BvhOptions{});
  expect_error(
      [&] {
        retarget_bvh(bvh, parse_rig_map(identity_map_json("\"Y\"", "0.01", {{"left_knee", "\"LeftKnee\""}}), "m"));
      },
      "rig map 'smpl': joint 'LeftKnee' (for left_knee) is not in the BVH");
  expect_error(
      [&] {
        retarget_bvh(
            bvh, parse_rig_map(identity_map_json("\"Y\"", "0.01", {{"left_ankle", "\"End Site of left_knee\""}}), "m"));
      },
      "joint 'left_knee' has no End Site");
  // An End Site that exists is fine.
  const auto r =
      retarget_bvh(bvh, parse_rig_map(identity_map_json("\"Y\"", "0.01", {{"head", "\"End Site of head\""}}), "m"));
  EXPECT_EQ(num_frames(r.joints), 20);
  formats::Bvh empty = bvh;
  empty.frames = 0;
  empty.motion.clear();
  expect_error([&] { retarget_bvh(empty, parse_rig_map(identity_map_json(), "m")); }, "the BVH has no frames");
}
