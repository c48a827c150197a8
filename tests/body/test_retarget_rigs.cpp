// The rig maps of ../shared/data/mocap_extra (data/rigs/{keijiro_unity_neo, animdrawings_fair1,
// animdrawings_cmu1}.json) and the BVH feature the first needs: Blender's exports write every
// joint's whole local translation into its position channels (rig map "position_channels":
// "replace").
//
// The fixture tests write a few-frame BVH with each rig's real hierarchy (joint names, parents,
// rest OFFSETs rounded from the corpus file named, End Sites, channel lists and orders) playing
// smooth moderate motion, and check that its map loads and retargets it upright, not mirrored,
// with the feet on the floor, every articulated bone along the rig's. The corpus test runs the
// 11 real clips.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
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
#include "teach/prepare/retarget.h"
#include "test_util.h"

using namespace teach;
using namespace teach::body;
using namespace teach::prepare;
using namespace teach::formats;

namespace {

constexpr double kTwoPi = 2 * kPi;

struct FixtureJoint {
  const char* name;
  const char* parent;  // "" for the root
  Vec3 offset;
  std::optional<Vec3> end_site;
  const char* channels;  // "Xp Yp Zp Xr Yr Zr": position / rotation channels in file order
};

// bvh/cmu_keijiro_unity/85_03.bvh (Blender 3.4 export; its rest pose is frame 0, upright).
const std::vector<FixtureJoint> kNeo = {
    {"Neo_Hips", "", {-5.75, 92.01, 64.21}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_LeftUpLeg", "Neo_Hips", {-9.15, -4.1, 0.07}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_LeftLeg", "Neo_LeftUpLeg", {-5.2, -40.03, -4.89}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_LeftFoot", "Neo_LeftLeg", {-7.38, -42.26, 11.09}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_LeftToeBase", "Neo_LeftFoot", {-5.75, -3.78, -10.37}, Vec3{1.83, -11.86, 3.3}, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_RightUpLeg", "Neo_Hips", {9.13, -4.12, -0.48}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_RightLeg", "Neo_RightUpLeg", {7.41, -39.65, -5.08}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_RightFoot", "Neo_RightLeg", {6.23, -42.62, 10.4}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_RightToeBase", "Neo_RightFoot", {4.76, -3.78, -10.86}, Vec3{1.52, 11.86, -3.46}, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_Spine", "Neo_Hips", {-0.01, 9.73, -0.64}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_Spine1", "Neo_Spine", {-0.04, 17.14, 0.1}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_Spine2", "Neo_Spine1", {-0.12, 13.88, 0.1}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_LeftShoulder", "Neo_Spine2", {-8.99, 13.12, 2.54}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_LeftArm", "Neo_LeftShoulder", {-8.21, -8.57, 0.2}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_LeftForeArm", "Neo_LeftArm", {-4.33, -23.4, 3.8}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_LeftHand", "Neo_LeftForeArm", {-3.22, -9.27, -25.5}, Vec3{20.61, 15.85, -8.4}, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_RightShoulder", "Neo_Spine2", {8.78, 13.39, 1.71}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_RightArm", "Neo_RightShoulder", {9.18, -7.53, -0.13}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_RightForeArm", "Neo_RightArm", {7.49, -22.77, 2.44}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_RightHand", "Neo_RightForeArm", {0.61, -15.5, -22.49}, Vec3{15.77, -18.17, 12.96}, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_Neck", "Neo_Spine2", {-0.28, 18.63, 0.21}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Neo_Head", "Neo_Neck", {0.04, 11.36, -6.77}, Vec3{-0.46, -10.09, -8.53}, "Xp Yp Zp Xr Yr Zr"},
};

// bvh/animdrawings_fair1/dab.bvh (Z up, inches).
const std::vector<FixtureJoint> kFair1 = {
    {"Hips", "", {0, 0, 0}, std::nullopt, "Xp Yp Zp Xr Yr Zr"},
    {"Spine", "Hips", {0, 1.15, 1.73}, std::nullopt, "Xr Yr Zr"},
    {"Spine1", "Spine", {0, 0.4, 2.27}, std::nullopt, "Xr Yr Zr"},
    {"Spine2", "Spine1", {0, 0.2, 2.3}, std::nullopt, "Xr Yr Zr"},
    {"Spine3", "Spine2", {0, 0, 2.31}, std::nullopt, "Xr Yr Zr"},
    {"Neck", "Spine3", {0, -0.86, 6.05}, std::nullopt, "Xr Yr Zr"},
    {"Head", "Neck", {0, -0.55, 3.12}, Vec3{0, 0, 3.73}, "Xr Yr Zr"},
    {"RightShoulder", "Spine3", {-0.79, -1.31, 4.26}, std::nullopt, "Xr Yr Zr"},
    {"RightArm", "RightShoulder", {-3.92, 0, 0}, std::nullopt, "Xr Yr Zr"},
    {"RightForeArm", "RightArm", {-6.91, 0, 0}, std::nullopt, "Xr Yr Zr"},
    {"RightHand", "RightForeArm", {-6.1, 0, 0}, std::nullopt, "Xr Yr Zr"},
    {"RightHandEnd", "RightHand", {-1.75, 0, 0}, Vec3{-1.75, 0, 0}, "Xr Yr Zr"},
    {"RightHandThumb1", "RightHand", {-0.7, -1.17, -0.47}, Vec3{-1.69, -0.45, 0}, "Yr Xr Zr"},
    {"LeftShoulder", "Spine3", {0.79, -1.31, 4.26}, std::nullopt, "Xr Yr Zr"},
    {"LeftArm", "LeftShoulder", {3.92, 0, 0}, std::nullopt, "Xr Yr Zr"},
    {"LeftForeArm", "LeftArm", {6.91, 0, 0}, std::nullopt, "Xr Yr Zr"},
    {"LeftHand", "LeftForeArm", {6.1, 0, 0}, std::nullopt, "Xr Yr Zr"},
    {"LeftHandEnd", "LeftHand", {1.75, 0, 0}, Vec3{1.75, 0, 0}, "Xr Yr Zr"},
    {"LeftHandThumb1", "LeftHand", {0.7, -1.17, -0.47}, Vec3{1.69, -0.45, 0}, "Yr Xr Zr"},
    {"RightUpLeg", "Hips", {-2.34, 0, -0.68}, std::nullopt, "Xr Yr Zr"},
    {"RightLeg", "RightUpLeg", {0, 0, -10.74}, std::nullopt, "Xr Yr Zr"},
    {"RightFoot", "RightLeg", {0, 0, -10.93}, std::nullopt, "Xr Yr Zr"},
    {"RightToeBase", "RightFoot", {0, -4.09, -1.49}, Vec3{0, -1.89, 0}, "Xr Yr Zr"},
    {"LeftUpLeg", "Hips", {2.34, 0, -0.68}, std::nullopt, "Xr Yr Zr"},
    {"LeftLeg", "LeftUpLeg", {0, 0, -10.74}, std::nullopt, "Xr Yr Zr"},
    {"LeftFoot", "LeftLeg", {0, 0, -10.93}, std::nullopt, "Xr Yr Zr"},
    {"LeftToeBase", "LeftFoot", {0, -4.09, -1.49}, Vec3{0, -1.89, 0}, "Xr Yr Zr"},
};

// bvh/animdrawings_cmu1/jumping_jacks.bvh (Y up, CMU units).
const std::vector<FixtureJoint> kCmu1 = {
    {"Hips", "", {0, 0, 0}, std::nullopt, "Xp Yp Zp Zr Yr Xr"},
    {"LHipJoint", "Hips", {0, 0, 0}, std::nullopt, "Zr Yr Xr"},
    {"LeftHip", "LHipJoint", {1.62, -1.81, 0.67}, std::nullopt, "Zr Yr Xr"},
    {"LeftKnee", "LeftHip", {2.57, -7.06, 0}, std::nullopt, "Zr Yr Xr"},
    {"LeftAnkle", "LeftKnee", {2.52, -6.92, 0}, std::nullopt, "Zr Yr Xr"},
    {"LeftToe", "LeftAnkle", {0.23, -0.64, 2.1}, Vec3{0, 0, 1.1}, "Zr Yr Xr"},
    {"RHipJoint", "Hips", {0, 0, 0}, std::nullopt, "Zr Yr Xr"},
    {"RightHip", "RHipJoint", {-1.48, -1.81, 0.67}, std::nullopt, "Zr Yr Xr"},
    {"RightKnee", "RightHip", {-2.63, -7.23, 0}, std::nullopt, "Zr Yr Xr"},
    {"RightAnkle", "RightKnee", {-2.55, -7, 0}, std::nullopt, "Zr Yr Xr"},
    {"RightToe", "RightAnkle", {-0.23, -0.63, 2.12}, Vec3{0, 0, 1.11}, "Zr Yr Xr"},
    {"lowerback", "Hips", {0, 0, 0}, std::nullopt, "Zr Yr Xr"},
    {"Chest", "lowerback", {-0.02, 2.08, -0.17}, std::nullopt, "Zr Yr Xr"},
    {"Chest2", "Chest", {0.05, 2.08, -0.03}, std::nullopt, "Zr Yr Xr"},
    {"lowerneck", "Chest2", {0, 0, 0}, std::nullopt, "Zr Yr Xr"},
    {"Neck", "lowerneck", {-0.11, 1.6, 0.31}, std::nullopt, "Zr Yr Xr"},
    {"Head", "Neck", {0.08, 1.66, -0.31}, Vec3{0.04, 1.69, -0.14}, "Zr Yr Xr"},
    {"LeftCollar", "Chest2", {0, 0, 0}, std::nullopt, "Zr Yr Xr"},
    {"LeftShoulder", "LeftCollar", {3.52, 0.73, -0.55}, std::nullopt, "Zr Xr Yr"},
    {"LeftElbow", "LeftShoulder", {0, -5.32, 0}, std::nullopt, "Zr Xr Yr"},
    {"LeftWrist", "LeftElbow", {0, -3.48, 0}, std::nullopt, "Zr Xr Yr"},
    {"lhand", "LeftWrist", {0, 0, 0}, std::nullopt, "Zr Xr Yr"},
    {"LFingers", "lhand", {0, -0.57, 0}, Vec3{0, -0.46, 0}, "Zr Xr Yr"},
    {"LThumb", "LeftWrist", {0, 0, 0}, Vec3{0, -0.47, 0.47}, "Zr Xr Yr"},
    {"RightCollar", "Chest2", {0, 0, 0}, std::nullopt, "Zr Yr Xr"},
    {"RightShoulder", "RightCollar", {-3.42, 0.94, -0.1}, std::nullopt, "Zr Xr Yr"},
    {"RightElbow", "RightShoulder", {0, -5.34, 0}, std::nullopt, "Zr Xr Yr"},
    {"RightWrist", "RightElbow", {0, -3.64, 0}, std::nullopt, "Zr Xr Yr"},
    {"rhand", "RightWrist", {0, 0, 0}, std::nullopt, "Zr Xr Yr"},
    {"RFingers", "rhand", {0, -0.73, 0}, Vec3{0, -0.59, 0}, "Zr Xr Yr"},
    {"RThumb", "RightWrist", {0, 0, 0}, Vec3{0, -0.6, 0.6}, "Zr Xr Yr"},
};

std::vector<formats::BvhChannel> parse_channels(const std::string& s) {
  using C = formats::BvhChannel;
  std::vector<C> out;
  std::istringstream in(s);
  std::string t;
  while (in >> t) {
    const int axis = t[0] - 'X';
    out.push_back(static_cast<C>((t[1] == 'p' ? 0 : 3) + axis));
  }
  return out;
}

struct FixtureMotion {
  double fps = 30;
  int64_t frames = 24;
  Vec3 root_start;                 // the root's position channels at frame 0 (file units)
  Vec3 root_velocity;              // file units per second
  double max_deg = 15;             // amplitude bound of every rotation channel's sinusoid
  bool blender_positions = false;  // non-root position channels hold the OFFSET (Blender's export)
  uint64_t seed = 11;
};

// The rig's hierarchy playing smooth motion: each rotation channel a sinusoid of up to
// max_deg degrees at 0.3..1.2 Hz (random, fixed seed), the root translating steadily.
formats::Bvh rig_fixture(const std::vector<FixtureJoint>& rig, const FixtureMotion& fm) {
  formats::Bvh bvh;
  bvh.source = "fixture";
  bvh.frame_time = 1.0 / fm.fps;
  bvh.frames = fm.frames;
  std::map<std::string, int> index;
  for (const auto& j : rig) {
    formats::BvhJoint bj;
    bj.name = j.name;
    bj.parent = std::string(j.parent).empty() ? -1 : index.at(j.parent);
    bj.offset = j.offset;
    bj.end_site = j.end_site;
    bj.channels = parse_channels(j.channels);
    index[j.name] = static_cast<int>(bvh.joints.size());
    bvh.joints.push_back(bj);
  }
  std::mt19937_64 rng(fm.seed);
  auto uniform = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  const int nch = bvh.num_channels();
  std::vector<std::array<double, 3>> wave(static_cast<size_t>(nch));  // amp, freq, phase
  for (auto& w : wave) w = {(uniform() * 2 - 1) * fm.max_deg, 0.3 + 0.9 * uniform(), uniform() * kTwoPi};
  for (int64_t f = 0; f < fm.frames; ++f) {
    const double t = double(f) / fm.fps;
    int c = 0;
    for (const auto& j : bvh.joints) {
      for (auto ch : j.channels) {
        double v;
        if (formats::is_rotation(ch)) {
          const auto& w = wave[static_cast<size_t>(c)];
          v = w[0] * std::sin(kTwoPi * w[1] * t + w[2]);
        } else {
          const int a = formats::channel_axis(ch);
          v = j.parent < 0 ? fm.root_start[a] + fm.root_velocity[a] * t : (fm.blender_positions ? j.offset[a] : 0.0);
        }
        bvh.motion.push_back(v);
        ++c;
      }
    }
  }
  // Through the text, as a file would be read.
  return formats::parse_bvh(formats::format_bvh(bvh), "fixture.bvh");
}

// Euler angles (degrees) with R = Rx(x) Ry(y) Rz(z), the channel order "Xrotation Yrotation
// Zrotation"; moderate rotations keep y away from +-90 degrees.
std::array<double, 3> xyz_degrees(const Mat3& R) {
  const double y = std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  const double z = std::atan2(-R(0, 1), R(0, 0));
  const double x = std::atan2(-R(1, 2), R(2, 2));
  const double k = 180.0 / kPi;
  return {x * k, y * k, z * k};
}

// The same world motion over another rest pose, as Blender writes it when the armature's rest
// (edit) pose differs (85_04.bvh's is not upright): with a frame change B_j per joint, local
// rotations R'_j = B_parent^T R_j B_j, OFFSETs o'_j = B_parent^T o_j, End Sites B_j^T e_j;
// every joint's position channels hold its new OFFSET, the root's its world position. Every
// joint's world position is unchanged. Needs 6 channels "Xp Yp Zp Xr Yr Zr" on every joint.
formats::Bvh with_rest_pose_changed(const formats::Bvh& in, uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  const size_t n = in.joints.size();
  std::vector<Mat3> B(n);
  for (auto& b : B) {
    Vec3 axis{uniform() - 0.5, uniform() - 0.5, uniform() - 0.5};
    axis = (1.0 / norm(axis)) * axis;
    const double angle = (0.5 + uniform()) * 2.5;  // 1.25..3.75 rad: far from upright
    const Mat3 K = skew(axis);
    Mat3 R;
    const Mat3 K2 = K * K;
    for (int i = 0; i < 9; ++i)
      R.m[i] = (i % 4 == 0 ? 1.0 : 0.0) + std::sin(angle) * K.m[i] + (1 - std::cos(angle)) * K2.m[i];
    b = R;
  }
  formats::Bvh out = in;
  auto parent_B = [&](size_t j) { return in.joints[j].parent < 0 ? Mat3{} : B[size_t(in.joints[j].parent)]; };
  for (size_t j = 0; j < n; ++j) {
    out.joints[j].offset = parent_B(j).transpose() * in.joints[j].offset;
    if (in.joints[j].end_site) out.joints[j].end_site = B[j].transpose() * *in.joints[j].end_site;
  }
  const int nch = in.num_channels();
  for (int64_t f = 0; f < in.frames; ++f) {
    const auto row = in.frame(f);
    double* dst = &out.motion[size_t(f * nch)];
    for (size_t j = 0; j < n; ++j) {
      const double* v = &row[j * 6];
      const std::array<int, 3> axes = {0, 1, 2};
      const std::array<double, 3> rad = {deg_to_rad(v[3]), deg_to_rad(v[4]), deg_to_rad(v[5])};
      const Mat3 R = parent_B(j).transpose() * euler_matrix(axes, rad) * B[j];
      const auto e = xyz_degrees(R);
      const Vec3 t = in.joints[j].parent < 0 ? Vec3{v[0], v[1], v[2]} : out.joints[j].offset;
      double* d = dst + j * 6;
      d[0] = t.x, d[1] = t.y, d[2] = t.z, d[3] = e[0], d[4] = e[1], d[5] = e[2];
    }
  }
  return formats::parse_bvh(formats::format_bvh(out), "rest-changed.bvh");
}

const Vec3& J(const std::vector<Vec3>& joints, int64_t f, int j) { return joints[size_t(f * kNumJoints + j)]; }

// Checks of a retargeted clip that every plausible human motion passes: every frame upright
// (head above the pelvis above the knees above the ankles), toes pointing forward (along
// left x up, so the body is not mirrored) and the feet on the floor.
void expect_plausible_body(const RetargetResult& r, const std::string& what) {
  const int64_t T = r.motion.frames();
  ASSERT_GT(T, 0);
  int forward = 0, upright = 0;
  std::vector<double> low;
  for (int64_t f = 0; f < T; ++f) {
    const auto& P = r.joints;
    upright += J(P, f, kHead).z > J(P, f, kPelvis).z && J(P, f, kPelvis).z > J(P, f, kLeftKnee).z &&
               J(P, f, kPelvis).z > J(P, f, kRightKnee).z && J(P, f, kLeftKnee).z > J(P, f, kLeftAnkle).z &&
               J(P, f, kRightKnee).z > J(P, f, kRightAnkle).z;
    const Vec3 ahead = cross(J(P, f, kLeftHip) - J(P, f, kRightHip), Vec3{0, 0, 1});
    forward += dot(J(P, f, kLeftFoot) - J(P, f, kLeftAnkle), ahead) > 0 &&
               dot(J(P, f, kRightFoot) - J(P, f, kRightAnkle), ahead) > 0;
    low.push_back(std::min(J(P, f, kLeftFoot).z, J(P, f, kRightFoot).z));
  }
  std::sort(low.begin(), low.end());
  const double head0 = J(r.joints, 0, kHead).z;
  std::printf("[%s] %lld frames, upright %d, toes forward %d, lowest foot %.3f..%.3f m, head %.2f m, scale %.3f\n",
              what.c_str(), static_cast<long long>(T), upright, forward, low.front(), low.back(), head0,
              r.quality.scale);
  EXPECT_EQ(upright, T) << what;
  EXPECT_EQ(forward, T) << what;
  EXPECT_GT(low.front(), -0.03) << what;
  EXPECT_LT(low.front(), 0.12) << what;
  EXPECT_GT(head0, 1.3) << what;  // SMPL-sized: the legs are scaled to SMPL's
  EXPECT_LT(head0, 1.8) << what;
  EXPECT_LT(r.quality.bone_mean_deg, 1e-3) << what;  // every articulated bone along the rig's
  EXPECT_LT(r.quality.bone_max_deg, 1e-2) << what;
  EXPECT_LT(r.quality.root_error_m, 0.03) << what;
  EXPECT_LT(r.quality.foot_height_error_m, 0.05) << what;
  EXPECT_LT(test::max_abs_diff(test::flat(forward_kinematics(r.motion.rots, r.motion.trans)), test::flat(r.joints)),
            1e-9);
}

RigMap rig(const std::string& name) { return load_rig_map(test::source_path("data/rigs/" + name + ".json")); }

// The leg (hip-knee-ankle) of a fixture hierarchy, file units, averaged over the sides.
double fixture_leg(const std::vector<FixtureJoint>& rig, const std::array<const char*, 4>& knees_ankles) {
  double s = 0;
  for (const auto* n : knees_ankles)
    for (const auto& j : rig)
      if (std::string(j.name) == n) s += norm(j.offset);
  return s / 2;
}

double smpl_leg() {
  auto len = [](int j) { return norm(Vec3{kRestOffsets[j][0], kRestOffsets[j][1], kRestOffsets[j][2]}); };
  return 0.5 * (len(kLeftKnee) + len(kLeftAnkle) + len(kRightKnee) + len(kRightAnkle));
}

}  // namespace

TEST(BvhPositionChannels, ReplaceReadsTheChannelsAsTheWholeTranslation) {
  // Two joints; the child has position channels holding its OFFSET, as Blender writes them.
  const auto bvh = formats::parse_bvh(
      "HIERARCHY\nROOT A\n{\n  OFFSET 1 2 3\n  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation\n"
      "  JOINT B\n  {\n    OFFSET 0 10 0\n    CHANNELS 4 Xposition Yposition Zposition Zrotation\n"
      "    End Site\n    {\n      OFFSET 0 5 0\n    }\n  }\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n"
      "4 5 6 0 0 0 0 10 0 90\n",
      "two.bvh");
  using P = formats::BvhPositionChannels;
  const auto add = formats::bvh_global_positions(bvh, 0);
  EXPECT_EQ(add.positions[0], (Vec3{5, 7, 9}));   // OFFSET + channels
  EXPECT_EQ(add.positions[1], (Vec3{5, 27, 9}));  // counted twice: 20 up
  const auto rep = formats::bvh_global_positions(bvh, 0, P::replace_offset);
  EXPECT_EQ(rep.positions[0], (Vec3{4, 5, 6}));   // the channels: the root's world position
  EXPECT_EQ(rep.positions[1], (Vec3{4, 15, 6}));  // 10 up
  const auto all = formats::bvh_global_positions(bvh, P::replace_offset);
  EXPECT_EQ(all.at(0).positions[1], rep.positions[1]);
  // Zrotation 90 turns B's End Site (0, 5, 0) to (-5, 0, 0).
  EXPECT_NEAR(rep.end_sites[1].x, -1, 1e-12);
  EXPECT_NEAR(rep.end_sites[1].y, 15, 1e-12);
  // Axes without a channel keep the OFFSET.
  const auto partial = formats::parse_bvh(
      "HIERARCHY\nROOT A\n{\n  OFFSET 1 2 3\n  CHANNELS 1 Yposition\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.5\n7\n",
      "partial.bvh");
  EXPECT_EQ(formats::bvh_global_positions(partial, 0, P::replace_offset).positions[0], (Vec3{1, 7, 3}));
  EXPECT_EQ(formats::bvh_global_positions(partial, 0).positions[0], (Vec3{1, 9, 3}));
}

TEST(RetargetRigMap, PositionChannelsKey) {
  const std::string base =
      R"({"rig": "r", "up_axis": "Y", "unit_scale": 0.01, "joints": {"pelvis": "a", "left_hip": "a", "right_hip": "a",
      "left_knee": "a", "right_knee": "a", "left_ankle": "a", "right_ankle": "a", "spine3": "a", "left_foot": "a",
      "right_foot": "a", "neck": "a", "head": "a", "left_shoulder": "a", "right_shoulder": "a", "left_elbow": "a",
      "right_elbow": "a", "left_wrist": "a", "right_wrist": "a"})";
  using P = formats::BvhPositionChannels;
  EXPECT_EQ(parse_rig_map(base + "}", "m").position_channels, P::add_to_offset);
  EXPECT_EQ(parse_rig_map(base + R"(, "position_channels": "add"})", "m").position_channels, P::add_to_offset);
  EXPECT_EQ(parse_rig_map(base + R"(, "position_channels": "replace"})", "m").position_channels, P::replace_offset);
  for (const std::string bad : {R"("absolute")", "1", "null"}) {
    try {
      parse_rig_map(base + R"(, "position_channels": )" + bad + "}", "m.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("rig map m.json: position_channels must be \"add\" or \"replace\""),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(RetargetNewRigs, KeijiroUnityNeoFixture) {
  const auto map = rig("keijiro_unity_neo");
  EXPECT_EQ(map.up_axis, 'Y');
  EXPECT_EQ(map.unit_scale, 0.01);
  EXPECT_EQ(map.position_channels, formats::BvhPositionChannels::replace_offset);
  FixtureMotion fm;
  fm.root_start = {-2.25, 92.0, 85.4};  // 85_03's frame 0: hips 92 cm up
  fm.root_velocity = {0, 0, -60};       // walking forward (-Z) at 0.6 m/s
  fm.blender_positions = true;
  const auto bvh = rig_fixture(kNeo, fm);
  const auto r = retarget_bvh(bvh, map);
  EXPECT_EQ(r.motion.frames(), fm.frames);
  EXPECT_EQ(r.quality.up_axis, 'Y');
  EXPECT_EQ(r.quality.unit_scale, 0.01);
  const double leg = fixture_leg(kNeo, {"Neo_LeftLeg", "Neo_LeftFoot", "Neo_RightLeg", "Neo_RightFoot"});
  EXPECT_NEAR(r.quality.scale, smpl_leg() / (0.01 * leg), 1e-9);
  expect_plausible_body(r, "keijiro_unity_neo");
  // The hips travel as the root channels say: 0.6 m/s for (T-1)/30 s, times the leg scale.
  const int64_t T = r.motion.frames();
  const Vec3 d = 0.5 * (J(r.joints, T - 1, kLeftHip) + J(r.joints, T - 1, kRightHip)) -
                 0.5 * (J(r.joints, 0, kLeftHip) + J(r.joints, 0, kRightHip));
  const Vec3 d_src = r.quality.scale * 0.01 * (double(T - 1) / 30) * Vec3{0, 60, 0};  // -Z (Y up) is +Y (Z up)
  EXPECT_LT(norm(d - d_src), 0.05) << d.x << " " << d.y << " " << d.z;

  // Read as OFFSET + channels, every bone would count twice: legs twice as long, the scale half.
  auto add = map;
  add.position_channels = formats::BvhPositionChannels::add_to_offset;
  EXPECT_NEAR(retarget_bvh(bvh, add).quality.scale / r.quality.scale, 0.5, 1e-9);
}

TEST(RetargetNewRigs, KeijiroRestPoseDoesNotMatter) {
  // 85_04.bvh: the armature's rest pose Blender wrote is not upright (its OFFSETs lie the body
  // over), but the motion is the same kind as the others'. With the channels replacing the
  // OFFSETs, a file whose rest pose differs retargets to the same body, frame for frame.
  const auto map = rig("keijiro_unity_neo");
  FixtureMotion fm;
  fm.root_start = {-12.8, 92.1, -35.5};
  fm.root_velocity = {20, 0, -40};
  fm.blender_positions = true;
  const auto upright = rig_fixture(kNeo, fm);
  const auto lying = with_rest_pose_changed(upright, 5);
  // The changed rest pose really is not upright: its rest head is not above its rest ankles.
  auto rest_pose = [](formats::Bvh b) {  // every channel zero: the OFFSETs
    std::fill(b.motion.begin(), b.motion.end(), 0.0);
    return formats::bvh_global_positions(b, 0);
  };
  const auto rest_up = rest_pose(upright), rest = rest_pose(lying);
  const Vec3 head_over_ankle =
      rest.positions[size_t(lying.find_joint("Neo_Head"))] - rest.positions[size_t(lying.find_joint("Neo_LeftFoot"))];
  const Vec3 up0 = rest_up.positions[size_t(upright.find_joint("Neo_Head"))] -
                   rest_up.positions[size_t(upright.find_joint("Neo_LeftFoot"))];
  std::printf("[rest pose] head - left ankle at rest: upright file (%.1f, %.1f, %.1f), changed (%.1f, %.1f, %.1f)\n",
              up0.x, up0.y, up0.z, head_over_ankle.x, head_over_ankle.y, head_over_ankle.z);
  EXPECT_LT(head_over_ankle.y, 0.8 * norm(head_over_ankle));
  const auto a = retarget_bvh(upright, map), b = retarget_bvh(lying, map);
  ASSERT_EQ(a.joints.size(), b.joints.size());
  EXPECT_LT(test::max_abs_diff(test::flat(a.joints), test::flat(b.joints)), 1e-5);
  expect_plausible_body(b, "keijiro, rest pose changed");
}

TEST(RetargetNewRigs, AnimDrawingsFair1Fixture) {
  const auto map = rig("animdrawings_fair1");
  EXPECT_EQ(map.up_axis, 'Z');
  EXPECT_EQ(map.unit_scale, 0.0254);
  EXPECT_EQ(map.position_channels, formats::BvhPositionChannels::add_to_offset);
  FixtureMotion fm;
  fm.fps = 119.875;  // jumping.bvh's rate: resampled to 30
  fm.frames = 96;
  fm.root_start = {-1.2, -0.5, 25.0};  // dab.bvh's frame 0: hips 25 in up
  fm.root_velocity = {0, -20, 0};      // forward is -Y
  const auto bvh = rig_fixture(kFair1, fm);
  const auto r = retarget_bvh(bvh, map);
  EXPECT_EQ(r.motion.frames(), static_cast<int64_t>(data::resample_indices(fm.frames, fm.fps, 30).size()));
  EXPECT_EQ(r.quality.up_axis, 'Z');
  const double leg = fixture_leg(kFair1, {"LeftLeg", "LeftFoot", "RightLeg", "RightFoot"});
  EXPECT_NEAR(r.quality.scale, smpl_leg() / (0.0254 * leg), 1e-9);
  expect_plausible_body(r, "animdrawings_fair1");
  // Its up axis is +Z: read as Y up, the body would lie on its back.
  auto yup = map;
  yup.up_axis = 'Y';
  const auto lying = retarget_bvh(bvh, yup);
  EXPECT_LT(J(lying.joints, 0, kHead).z - J(lying.joints, 0, kPelvis).z, 0.1);
}

TEST(RetargetNewRigs, AnimDrawingsCmu1Fixture) {
  const auto map = rig("animdrawings_cmu1");
  EXPECT_EQ(map.up_axis, 'Y');
  EXPECT_EQ(map.unit_scale, 0.056444);
  FixtureMotion fm;
  fm.fps = 1 / 0.03333;  // jumping_jacks.bvh's Frame Time
  fm.frames = 30;
  fm.root_start = {-2.0, 17.7, 0.1};  // its frame 0
  fm.root_velocity = {0, 0, 5};       // forward is +Z
  const auto bvh = rig_fixture(kCmu1, fm);
  const auto r = retarget_bvh(bvh, map);
  EXPECT_GE(r.motion.frames(), fm.frames - 1);
  EXPECT_EQ(r.quality.up_axis, 'Y');
  const double leg = fixture_leg(kCmu1, {"LeftKnee", "LeftAnkle", "RightKnee", "RightAnkle"});
  EXPECT_NEAR(r.quality.scale, smpl_leg() / (0.056444 * leg), 1e-9);
  expect_plausible_body(r, "animdrawings_cmu1");
}

// Every clip of ../shared/data/<folder>/labels.tsv with data/rigs/<rig>.json: within prepare's
// limits (bone mean < 5 deg, root < 0.03 m), at the clip's rate resampled to 30 fps, and mostly
// upright and facing along its toes (breakdance spends some time upside down).
void expect_corpus_retargets(const std::string& folder, int expected_clips,
                             const std::set<std::string>& expected_rigs) {
  std::istringstream in(test::read_text(test::shared_path("data/" + folder + "/labels.tsv")));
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
    return static_cast<size_t>(std::find(head.begin(), head.end(), n) - head.begin());
  };
  const size_t cf = col("file"), cr = col("rig"), cfps = col("fps"), cn = col("frames");
  ASSERT_LT(std::max({cf, cr, cfps, cn}), head.size());
  std::set<std::string> rigs;
  int clips = 0;
  while (std::getline(in, line)) {
    const auto v = split(line);
    if (v.size() <= std::max({cf, cr, cfps, cn})) continue;
    SCOPED_TRACE(v[cf]);
    ++clips;
    rigs.insert(v[cr]);
    const auto bvh = formats::load_bvh(test::shared_path("data/" + folder + "/" + v[cf]));
    ASSERT_EQ(bvh.frames, std::stoll(v[cn]));
    const auto r = retarget_bvh(bvh, rig(v[cr]));
    const auto& q = r.quality;
    const int64_t T = r.motion.frames();
    int upright = 0, forward = 0;
    for (int64_t f = 0; f < T; ++f) {
      upright += J(r.joints, f, kHead).z > J(r.joints, f, kPelvis).z;
      const Vec3 ahead = cross(J(r.joints, f, kLeftHip) - J(r.joints, f, kRightHip), Vec3{0, 0, 1});
      forward += dot(J(r.joints, f, kLeftFoot) - J(r.joints, f, kLeftAnkle), ahead) > 0;
    }
    std::printf(
        "[%s] %-20s %-40s %5lld frames  bone %.3g deg  torso %.2f deg  root %.4f m  foot %.4f m  "
        "scale %.3f  upright %.0f%%  toes forward %.0f%%\n",
        folder.c_str(), v[cr].c_str(), v[cf].c_str(), static_cast<long long>(T), q.bone_mean_deg, q.torso_mean_deg,
        q.root_error_m, q.foot_height_error_m, q.scale, 100.0 * upright / double(T), 100.0 * forward / double(T));
    const double fps = 1 / bvh.frame_time;
    EXPECT_NEAR(fps, std::stod(v[cfps]), 0.01);
    if (std::abs(fps - 30) < 0.01)
      EXPECT_GE(T, bvh.frames - 1);
    else if (fps < 30)  // ReActIdle's 24 fps is interpolated up to 30
      EXPECT_NEAR(double(T), double(bvh.frames - 1) * 30 / fps + 1, 2.0);
    else  // within a frame: a frame time written rounded (0.008333 s) moves the last sample
      EXPECT_NEAR(double(T), double(data::resample_indices(bvh.frames, fps, 30).size()), 1.0);
    EXPECT_LT(q.bone_mean_deg, 5.0);
    EXPECT_LT(q.root_error_m, 0.03);
    EXPECT_LT(q.foot_height_error_m, 0.05);
    EXPECT_GT(q.scale, 0.5);
    EXPECT_LT(q.scale, 2.0);
    EXPECT_GT(upright, 0.8 * double(T));
    // A running foot swings back with its toes pointing down and behind for a third of a stride.
    const bool running = v[col("text")].find("run") != std::string::npos;
    EXPECT_GT(forward, (running ? 0.5 : 0.8) * double(T));
  }
  EXPECT_EQ(clips, expected_clips);
  EXPECT_EQ(rigs, expected_rigs);
}

TEST(RetargetNewRigs, ExtraCorpusClips) {
  expect_corpus_retargets("mocap_extra", 11, {"keijiro_unity_neo", "animdrawings_fair1", "animdrawings_cmu1"});
}

// The three rigs of ../mocap_more (its rigs.md): CMU's ASF/AMC originals in metres, the action-class
// clips with cgspeed names in metres, and ReActIdle's Blender rig whose wrists and toes are End
// Sites.
TEST(RetargetNewRigs, MoreCorpusClips) {
  expect_corpus_retargets("mocap_more", 182, {"cmu_asf_m", "cmu_c2s", "reactidle_blender"});
}
