// Retargeting any humanoid BVH rig onto the 22-joint SMPL body (DEFINITIONS §1).
//
// Method: bone-direction IK. The rig's joints are mapped onto SMPL joints by a per-rig JSON map
// (data/rigs/*.json), their world positions come from the BVH's own FK, converted to metres and
// to teach's Z-up world, and scaled so the rig's legs are as long as SMPL's. Each SMPL joint
// then gets the rotation that points its SMPL bone along the rig's bone: the pelvis from the
// hip line and the spine, single-child joints by the minimal (swing) rotation from their
// parent's frame, spine3 (neck and collars) by a least-squares fit (Wahba). Joints a rig lacks
// (spine1/spine2, collars) are placed on the segment between their mapped neighbours at SMPL's
// proportions. Leaf joints (feet, head, wrists) keep their parent's orientation: the rigs give
// no direction for their roll.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "teach/body/motion.h"
#include "teach/body/skeleton.h"
#include "teach/formats/bvh.h"

namespace teach::prepare {

// One source point: a rig joint, or its End Site.
struct RigPoint {
  std::string joint;
  bool end_site = false;
};

struct RigMap {
  std::string rig;
  std::string description;
  char up_axis = 'Y';     // 'Y' or 'Z'; 0 = detect from the motion
  double unit_scale = 0;  // file units -> metres; 0 = detect from the body size
  // How the file's position channels combine with the OFFSETs ("replace" for Blender's exports).
  formats::BvhPositionChannels position_channels = formats::BvhPositionChannels::add_to_offset;
  // Per SMPL joint: the rig point(s) it sits at (averaged), empty when the rig has none.
  std::array<std::vector<RigPoint>, body::kNumJoints> points;
};

// Reads a map: {"rig", "description", "up_axis": "Y"|"Z"|"detect", "unit_scale": number|"detect",
// "position_channels": "add" (default) | "replace", "joints": {smpl_joint: "RigJoint" |
// "End Site of RigJoint" | [..] | null}}. The legs, arms, pelvis, spine3, neck and head must be
// mapped. Other keys (e.g. "forward", notes) are ignored.
RigMap load_rig_map(const std::filesystem::path& path);
RigMap parse_rig_map(const std::string& json_text, const std::string& name);

struct RetargetOptions {
  double target_fps = 30;
  double glitch_speed = 15;   // m/s: a main joint faster than this between frames is a glitch
  int max_glitch_frames = 6;  // longest spike that is repaired by interpolation
};

struct BoneError {
  std::string bone;  // "left_hip->left_knee"
  bool articulated;  // directed by its joint's rotation (else rigid torso structure)
  double mean_deg = 0, max_deg = 0;
};

struct RetargetQuality {
  std::vector<BoneError> bones;  // every bone whose two ends the rig maps
  double bone_mean_deg = 0;      // over articulated bones and frames
  double bone_max_deg = 0;
  double torso_mean_deg = 0;       // rigid torso bones (pelvis->hips/spine1, spine3->neck/collars)
  double root_error_m = 0;         // mean |hip centre (ours) - hip centre (scaled source)|
  double floor_shift_m = 0;        // vertical shift that puts our lowest foot at the source's
  double foot_height_error_m = 0;  // mean over frames |lowest foot (ours) - lowest foot (source)|
  double joint_error_m = 0;        // mean over mapped joints and frames (proportions differ)
  int glitch_frames_repaired = 0;
  double scale = 0;       // metres-to-SMPL leg-length factor applied
  double unit_scale = 0;  // file units -> metres used
  char up_axis = 'Y';
};

struct RetargetResult {
  body::Motion motion;       // global root + local rotations and translation, Z-up world
  std::vector<Vec3> joints;  // frames x 22: FK of the motion
  double fps = 30;
  RetargetQuality quality;
};

RetargetResult retarget_bvh(const formats::Bvh& bvh, const RigMap& map, const RetargetOptions& opt = {});

// Detection used when a map says "detect": the up axis is the axis along which the head is
// farthest from the ankles in the first frame; the unit makes the leg (hip-knee-ankle) about
// SMPL's length, snapped to m, cm, mm, inch or the CMU unit.
char detect_up_axis(const formats::Bvh& bvh, const RigMap& map);
double detect_unit_scale(const formats::Bvh& bvh, const RigMap& map);

}  // namespace teach::prepare
