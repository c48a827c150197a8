// glTF 2.0 binary (GLB) export of a MotionResult (DEFINITIONS §8), written with tinygltf; no torch.
//
// Y up, metres (teach's Z-up world converted with body::kZupToYup, the same rig as the BVH
// export: teach/io/smpl_rig.h). Contents:
// - nodes 0..21: the SMPL joints, named as SMPL, in SMPL index order under the root "pelvis";
//   rest translations are the DEFINITIONS §1 offsets (an upright T-pose facing +Z);
// - node 22 "body": a skinned mesh of one box per bone (parent joint to child joint, plus a
//   short box past each leaf), every vertex weighted 1.0 to the box's joint, one material;
//   a skin over the 22 joints with inverse bind matrices of the rest pose;
// - one animation "motion": per joint a rotation channel (quaternions), and the pelvis's
//   translation channel (its world position), one key per frame at time frame / fps, LINEAR;
// - the action texts: as `extras` of the scene and of the animation,
//   {"fps": fps, "frames": T, "actions": [{"text", "start_frame", "end_frame", "start_s",
//   "end_s"}, ...]} (end_frame exclusive, end_s = end_frame / fps), and as one marker node per
//   action at the scene root ("action 1: walk forward", on the ground under the pelvis at the
//   action's first frame) carrying that action's entry as its extras.
// FK of the written node hierarchy at key t gives C * joints[t] (float32 precision).
#pragma once

#include <filesystem>
#include <string>

#include "teach/body/motion_result.h"

namespace teach::io {

// The GLB bytes. Throws teach::Error for an invalid motion (body::validate).
std::string glb_bytes(const body::MotionResult& m);

// glb_bytes written atomically. Errors are one-line teach::Errors naming the path; no partial
// file is left behind.
void write_glb(const std::filesystem::path& path, const body::MotionResult& m);

// What the teach_gltf plugin exports (teach/core/plugin.h): glb_bytes on tinygltf.
struct GltfBackend {
  std::string (*glb_bytes)(const body::MotionResult&);
};

}  // namespace teach::io

extern "C" const teach::io::GltfBackend* teach_gltf_backend_v1();
