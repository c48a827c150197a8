// BVH export of a MotionResult on the SMPL skeleton (DEFINITIONS §8), no torch.
//
// Y up (teach's Z-up world converted with body::kZupToYup), the subject facing +Z in the rest
// pose (an upright T-pose: the DEFINITIONS §1 offsets); 22 joints named as SMPL, End Sites on the
// leaves (head, feet, wrists). ROOT pelvis: OFFSET 0 0 0 and 6 channels "Xposition Yposition
// Zposition Zrotation Xrotation Yrotation" (its world position and rotation); the other joints
// 3 channels "Zrotation Xrotation Yrotation" (local rotation Rz*Rx*Ry, degrees). Frame Time
// 1/fps. Reading it back with formats::load_bvh + bvh_global_positions gives C * joints *
// unit_scale (to the 6 decimals of the text).
#pragma once

#include <array>
#include <filesystem>

#include "teach/body/motion_result.h"
#include "teach/core/mat3.h"
#include "teach/formats/bvh.h"

namespace teach::io {

// Euler angles (radians) {z, x, y} with R = Rz(z) * Rx(x) * Ry(y), x in [-pi/2, pi/2]. At the
// gimbal lock (x = +-pi/2) y is 0 and z takes the whole remaining turn.
std::array<double, 3> euler_zxy(const Mat3& r);

// The Bvh (file units: metres times unit_scale). Throws teach::Error for an invalid motion
// (body::validate) or a unit_scale that is not positive and finite.
formats::Bvh smpl_bvh(const body::MotionResult& m, double unit_scale = 1.0);

// smpl_bvh written atomically with formats::write_bvh. unit_scale: 1 = metres, 100 = centimetres.
// Errors are one-line teach::Errors naming the path; no partial file is left behind.
void write_smpl_bvh(const std::filesystem::path& path, const body::MotionResult& m, double unit_scale = 1.0);

}  // namespace teach::io
