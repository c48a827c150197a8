// The 22-joint SMPL(-H) body skeleton (hands dropped), DEFINITIONS §1: the one place these numbers live.
//
// Rest offsets are child minus parent in SMPL's body frame (Y up, +X the subject's left,
// +Z forward), metres, neutral body with betas = 0. Offset 0 is the rest pelvis relative to
// the SMPL origin, so a posed pelvis is exactly trans + offset[0].
//
// World convention inside teach: the AMASS world, Z up. AMASS global orientations already
// contain the turn that stands the Y-up body up, so FK needs no extra conversion. Exporters
// (BVH, glTF: Y up) convert at the edge with kZupToYup.
#pragma once

#include <array>
#include <string_view>

#include "teach/teach.hpp"

namespace teach::body {

using teach::kNumJoints;  // the public API's (teach/teach.hpp)

// clang-format off: tables laid out by hand
inline constexpr std::array<std::string_view, kNumJoints> kJointNames = {
    "pelvis",     "left_hip",    "right_hip",    "spine1",     "left_knee",     "right_knee",
    "spine2",     "left_ankle",  "right_ankle",  "spine3",     "left_foot",     "right_foot",
    "neck",       "left_collar", "right_collar", "head",       "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist",   "right_wrist"};

inline constexpr std::array<int, kNumJoints> kParents = {-1, 0, 0, 0, 1,  2,  3,  4,  5,  6,  7,
                                                         8,  9, 9, 9, 12, 13, 14, 16, 17, 18, 19};

inline constexpr std::array<std::array<double, 3>, kNumJoints> kRestOffsets = {{
    {-0.001795, -0.223333, 0.028219}, {0.069520, -0.091407, -0.006815},  {-0.067671, -0.090522, -0.004320},
    {-0.002533, 0.108963, -0.026696}, {0.034276, -0.375198, -0.004496},  {-0.038290, -0.382569, -0.008850},
    {0.005487, 0.135180, 0.001092},   {-0.013595, -0.397961, -0.043693}, {0.015774, -0.398415, -0.042312},
    {0.001457, 0.052922, 0.025425},   {0.026358, -0.055791, 0.119288},   {-0.025372, -0.048144, 0.123348},
    {-0.002778, 0.213871, -0.042857}, {0.078845, 0.121750, -0.034090},   {-0.081759, 0.118833, -0.038615},
    {0.005152, 0.064969, 0.051349},   {0.090977, 0.030469, -0.008868},   {-0.096012, 0.032551, -0.009144},
    {0.259612, -0.012772, -0.027456}, {-0.253742, -0.013329, -0.021400}, {0.249234, 0.008986, -0.001171},
    {-0.255299, 0.007773, -0.005560},
}};
// clang-format on

// Named indices used across the pipeline (metrics, retargeting, exporters).
enum Joint : int {
  kPelvis = 0,
  kLeftHip = 1,
  kRightHip = 2,
  kSpine1 = 3,
  kLeftKnee = 4,
  kRightKnee = 5,
  kSpine2 = 6,
  kLeftAnkle = 7,
  kRightAnkle = 8,
  kSpine3 = 9,
  kLeftFoot = 10,
  kRightFoot = 11,
  kNeck = 12,
  kLeftCollar = 13,
  kRightCollar = 14,
  kHead = 15,
  kLeftShoulder = 16,
  kRightShoulder = 17,
  kLeftElbow = 18,
  kRightElbow = 19,
  kLeftWrist = 20,
  kRightWrist = 21,
};

// Maps a Z-up world point (x, y, z) to a Y-up one: (x, z, -y). A rotation of -90 degrees
// about X; its inverse is kYupToZup.
inline constexpr std::array<std::array<double, 3>, 3> kZupToYup = {{{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}};
inline constexpr std::array<std::array<double, 3>, 3> kYupToZup = {{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}};

// Index of a joint name, or -1.
constexpr int joint_index(std::string_view name) {
  for (int i = 0; i < kNumJoints; ++i)
    if (kJointNames[i] == name) return i;
  return -1;
}

}  // namespace teach::body
