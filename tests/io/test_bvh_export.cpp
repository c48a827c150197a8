// SMPL BVH export: the file read back with the project's BVH reader and its FK reproduces the
// motion's joints in Y-up (metres and centimetres), the structure is the SMPL skeleton, the
// ZXY Euler decomposition (gimbal lock included), and failures leave no partial file.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "io/export_test_util.h"
#include "motion_fixture.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/formats/bvh.h"
#include "teach/io/bvh_export.h"
#include "test_util.h"

namespace teach::io {
namespace {

namespace fs = std::filesystem;
using teach::test::TempDir;

constexpr int kZXY[3] = {2, 0, 1};

Mat3 from_zxy(const std::array<double, 3>& e) { return euler_matrix(kZXY, e); }

double max_abs_diff(const Mat3& a, const Mat3& b) {
  double d = 0;
  for (int k = 0; k < 9; ++k) d = std::max(d, std::abs(a.m[size_t(k)] - b.m[size_t(k)]));
  return d;
}

// Largest distance between the BVH's FK (file units) and C * joints * scale over all frames.
double max_fk_error(const formats::Bvh& bvh, const body::MotionResult& m, double scale) {
  const auto poses = formats::bvh_global_positions(bvh);
  double worst = 0;
  for (int64_t t = 0; t < m.frames; ++t)
    for (int j = 0; j < 22; ++j) {
      const int b = bvh.find_joint(body::kJointNames[size_t(j)]);
      EXPECT_GE(b, 0) << body::kJointNames[size_t(j)];
      if (b < 0) return 1e9;
      const Vec3 want = scale * test::yup_joint(m, t, j);
      worst = std::max(worst, norm(poses[size_t(t)].positions[size_t(b)] - want));
    }
  return worst;
}

TEST(SmplBvhExport, RoundTripFkMatchesJointsInMetres) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(90, 30);
  write_smpl_bvh(dir / "m.bvh", m, 1.0);
  const formats::Bvh bvh = formats::load_bvh(dir / "m.bvh");
  ASSERT_EQ(bvh.frames, 90);
  EXPECT_NEAR(bvh.frame_time, 1.0 / 30, 1e-15);
  const double err = max_fk_error(bvh, m, 1.0);
  RecordProperty("max_fk_error_m", std::to_string(err));
  EXPECT_LT(err, 1e-4);
  // 6 decimals of metres and degrees give far better than the bound above.
  EXPECT_LT(err, 5e-6);
}

TEST(SmplBvhExport, RoundTripFkMatchesJointsInCentimetres) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(60, 20);
  write_smpl_bvh(dir / "m.bvh", m, 100.0);
  const formats::Bvh bvh = formats::load_bvh(dir / "m.bvh");
  ASSERT_EQ(bvh.frames, 60);
  EXPECT_NEAR(bvh.frame_time, 1.0 / 20, 1e-15);
  // Offsets are in centimetres: the left knee's is 100x DEFINITIONS §1's.
  const auto& knee = bvh.joints[size_t(bvh.find_joint("left_knee"))];
  EXPECT_NEAR(knee.offset.y, -37.5198, 1e-9);
  EXPECT_LT(max_fk_error(bvh, m, 100.0), 1e-4);  // in centimetres
}

TEST(SmplBvhExport, HierarchyIsTheSmplSkeleton) {
  const formats::Bvh bvh = smpl_bvh(fixtures::fixture_motion(4, 30));
  ASSERT_EQ(bvh.joints.size(), 22u);
  std::set<std::string> leaves;
  for (const auto& bj : bvh.joints) {
    const int j = body::joint_index(bj.name);
    ASSERT_GE(j, 0) << bj.name;
    const int par = body::kParents[size_t(j)];
    if (par < 0) {
      EXPECT_EQ(bj.parent, -1);
      EXPECT_EQ(bj.offset, Vec3{});
      using C = formats::BvhChannel;
      EXPECT_EQ(bj.channels,
                (std::vector<C>{C::Xposition, C::Yposition, C::Zposition, C::Zrotation, C::Xrotation, C::Yrotation}));
    } else {
      ASSERT_GE(bj.parent, 0);
      EXPECT_EQ(bvh.joints[size_t(bj.parent)].name, body::kJointNames[size_t(par)]) << bj.name;
      const auto& o = body::kRestOffsets[size_t(j)];
      EXPECT_EQ(bj.offset, (Vec3{o[0], o[1], o[2]})) << bj.name;
      using C = formats::BvhChannel;
      EXPECT_EQ(bj.channels, (std::vector<C>{C::Zrotation, C::Xrotation, C::Yrotation})) << bj.name;
    }
    if (bj.end_site) leaves.insert(bj.name);
  }
  EXPECT_EQ(leaves, (std::set<std::string>{"head", "left_foot", "right_foot", "left_wrist", "right_wrist"}));
  // The rest pose stands upright in Y-up: the head above the pelvis, the feet below.
  const formats::Bvh rest = [&] {
    formats::Bvh b = bvh;
    std::fill(b.motion.begin(), b.motion.end(), 0.0);
    return b;
  }();
  const auto pose = formats::bvh_global_positions(rest, 0);
  EXPECT_GT(pose.positions[size_t(rest.find_joint("head"))].y, 0.5);
  EXPECT_LT(pose.positions[size_t(rest.find_joint("left_foot"))].y, -0.8);
  EXPECT_GT(pose.positions[size_t(rest.find_joint("left_wrist"))].x, 0.5);  // +X: the subject's left
}

TEST(SmplBvhExport, EulerZxyReproducesRotations) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  for (int i = 0; i < 2000; ++i) {
    const Mat3 r = axis_rotation(0, u(rng)) * axis_rotation(1, u(rng)) * axis_rotation(2, u(rng));
    const auto e = euler_zxy(r);
    EXPECT_LE(std::abs(e[1]), kPi / 2 + 1e-15);
    ASSERT_LT(max_abs_diff(from_zxy(e), r), 1e-12) << i;
  }
  // Angles in range come back unchanged.
  const std::array<double, 3> a{0.3, -0.7, 2.9};
  const auto b = euler_zxy(from_zxy(a));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(b[size_t(k)], a[size_t(k)], 1e-12);
}

TEST(SmplBvhExport, EulerZxyHandlesGimbalLock) {
  for (double x : {kPi / 2, -kPi / 2}) {
    for (double z : {0.0, 0.4, -2.5, kPi}) {
      for (double y : {0.0, 0.9, -1.7}) {
        const Mat3 r = from_zxy({z, x, y});
        const auto e = euler_zxy(r);
        EXPECT_TRUE(std::isfinite(e[0]) && std::isfinite(e[1]) && std::isfinite(e[2]));
        EXPECT_NEAR(e[1], x, 1e-7);
        EXPECT_LT(max_abs_diff(from_zxy(e), r), 1e-12) << "x " << x << " z " << z << " y " << y;
      }
    }
    // Next to the lock, too.
    for (double eps : {1e-6, 1e-9, 1e-13}) {
      const Mat3 r = from_zxy({0.8, x - (x > 0 ? eps : -eps), -1.1});
      EXPECT_LT(max_abs_diff(from_zxy(euler_zxy(r)), r), 1e-12) << eps;
    }
  }
}

TEST(SmplBvhExport, GimbalPosesRoundTripThroughTheFile) {
  // Elbows bent exactly to the ZXY lock (x = +-90 deg) and the root turned to it in Y-up.
  body::MotionResult m = fixtures::fixture_motion(12, 30);
  const Mat3 Cinv = [] {
    Mat3 c;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) c(r, k) = body::kYupToZup[size_t(r)][size_t(k)];
    return c;
  }();
  for (int64_t t = 0; t < m.frames; ++t) {
    const double s = 0.2 * double(t);
    test::set_motion_rot(m, t, body::kLeftElbow, from_zxy({0.3 + s, kPi / 2, -0.4}));
    test::set_motion_rot(m, t, body::kRightElbow, from_zxy({-0.2, -kPi / 2, 0.5 - s}));
    test::set_motion_rot(m, t, body::kPelvis, Cinv * from_zxy({s, kPi / 2, 0.1}));
  }
  test::recompute_joints(m);
  TempDir dir;
  write_smpl_bvh(dir / "g.bvh", m);
  EXPECT_LT(max_fk_error(formats::load_bvh(dir / "g.bvh"), m, 1.0), 1e-4);
}

TEST(SmplBvhExport, AnglesAreContinuousAcrossTheHalfTurn) {
  // The root turns steadily through +-180 deg about Y: the written Zrotation/Yrotation angles
  // never jump by more than the motion (no 360 deg wraps between frames).
  body::MotionResult m = fixtures::fixture_motion(80, 30);
  const Mat3 Cinv = [] {
    Mat3 c;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) c(r, k) = body::kYupToZup[size_t(r)][size_t(k)];
    return c;
  }();
  for (int64_t t = 0; t < m.frames; ++t) test::set_motion_rot(m, t, 0, Cinv * axis_rotation(1, 2.5 + 0.05 * double(t)));
  test::recompute_joints(m);
  const formats::Bvh bvh = smpl_bvh(m);
  const int nc = bvh.num_channels();
  for (int64_t t = 1; t < bvh.frames; ++t)
    for (int c = 0; c < nc; ++c)
      ASSERT_LT(std::abs(bvh.frame(t)[size_t(c)] - bvh.frame(t - 1)[size_t(c)]), 45.0)
          << "frame " << t << " channel " << c;
  EXPECT_LT(max_fk_error(bvh, m, 1.0), 1e-9);
}

void expect_write_error(const fs::path& path, const body::MotionResult& m, const std::string& needle,
                        double scale = 1.0) {
  teach::test::expect_write_error(
      path, [&] { write_smpl_bvh(path, m, scale); }, needle);
}

using teach::test::entries;

TEST(SmplBvhExport, BadMotionsAreOneLineErrorsAndWriteNothing) {
  TempDir dir;
  const fs::path out = dir / "bad.bvh";
  const body::MotionResult good = fixtures::fixture_motion(10, 30);
  body::MotionResult m = good;
  m.frames = 0;
  m.rots.clear();
  m.transl.clear();
  m.joints.clear();
  m.lengths = {0, 0};
  expect_write_error(out, m, "no frames");
  m = good;
  m.fps = 0;
  expect_write_error(out, m, "fps");
  m = good;
  m.joints.pop_back();
  expect_write_error(out, m, "do not match");
  m = good;
  m.rots[100] = std::numeric_limits<double>::quiet_NaN();
  expect_write_error(out, m, "non-finite");
  m = good;
  m.lengths = {3, 3};
  expect_write_error(out, m, "sum to 6");
  for (double s : {0.0, -1.0, std::numeric_limits<double>::infinity()}) expect_write_error(out, good, "unit scale", s);
  EXPECT_EQ(entries(dir.path()), 0u);
}

TEST(SmplBvhExport, FailedWritesLeaveNoPartialFile) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(10, 30);
  // A missing directory.
  EXPECT_THROW(write_smpl_bvh(dir / "no" / "such" / "m.bvh", m), teach::Error);
  EXPECT_FALSE(fs::exists(dir / "no"));
  // A target that is a directory: the rename fails and the temp file goes away.
  fs::create_directory(dir / "taken.bvh");
  EXPECT_THROW(write_smpl_bvh(dir / "taken.bvh", m), teach::Error);
  EXPECT_EQ(entries(dir.path()), 1u);
  // A previous file survives a failed export untouched.
  test::write_text(dir / "old.bvh", "previous contents");
  body::MotionResult bad = m;
  bad.transl.push_back(0);
  EXPECT_THROW(write_smpl_bvh(dir / "old.bvh", bad), teach::Error);
  EXPECT_EQ(test::read_text(dir / "old.bvh"), "previous contents");
  EXPECT_EQ(entries(dir.path()), 2u);
  // And is replaced whole by a good one.
  write_smpl_bvh(dir / "old.bvh", m);
  EXPECT_EQ(formats::load_bvh(dir / "old.bvh").frames, 10);
  EXPECT_EQ(entries(dir.path()), 2u);
}

}  // namespace
}  // namespace teach::io
