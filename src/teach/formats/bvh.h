// BVH (Biovision hierarchy) motion files: a strict reader, forward kinematics and a writer.
//
// Reader: any hierarchy (one or more ROOTs, JOINTs, End Sites), per-joint channel lists of any
// order and count, LF or CRLF line ends, tabs, blank lines and whole-line comments ('#' or
// '//'). Every problem is a one-line teach::Error "file:line: what", e.g. unbalanced braces,
// unknown keywords, a frame row with the wrong number of values, non-numeric or non-finite
// values, a Frames: count that does not match the rows, a Frame Time <= 0, duplicate names.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "teach/core/mat3.h"

namespace teach::formats {

enum class BvhChannel : uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

const char* channel_name(BvhChannel c);
inline bool is_rotation(BvhChannel c) { return c >= BvhChannel::Xrotation; }
inline int channel_axis(BvhChannel c) { return int(c) % 3; }  // 0 = X, 1 = Y, 2 = Z

struct BvhJoint {
  std::string name;
  int parent = -1;                   // index into Bvh::joints; -1 for a ROOT
  Vec3 offset;                       // from the parent joint, file units
  std::vector<BvhChannel> channels;  // in file order
  std::optional<Vec3> end_site;      // the End Site's offset from this joint, if it has one
};

struct Bvh {
  // File order (depth-first, a parent before its children); frame rows hold each joint's
  // channels in this order.
  std::vector<BvhJoint> joints;
  double frame_time = 0;  // seconds per frame
  int64_t frames = 0;
  std::vector<double> motion;  // frames x num_channels(), row-major; degrees and file units
  std::string source;          // where it was read from; labels error messages

  int num_channels() const;
  int find_joint(std::string_view name) const;  // -1 if absent
  std::span<const double> frame(int64_t f) const;
};

// `name` labels error messages.
Bvh parse_bvh(std::string_view text, const std::string& name);
Bvh load_bvh(const std::filesystem::path& path);

// BVH text that parse_bvh reads back to the same structure; values in fixed notation with 6
// decimals, the frame time exactly. Validates the structure and values first.
std::string format_bvh(const Bvh& bvh);
// format_bvh written atomically (teach/core/atomic_file.h: the old file survives any error).
void write_bvh(const std::filesystem::path& path, const Bvh& bvh);

// World transforms of one frame, in file units and axes.
struct BvhPose {
  std::vector<Vec3> positions;  // per joint
  std::vector<Mat3> rotations;  // per joint, global
  std::vector<Vec3> end_sites;  // per joint: its End Site's position, or the joint's own when it has none
};

// How a joint's position channels combine with its OFFSET. Files disagree: most tools add them
// (the usual root has OFFSET 0 0 0, so either reading works there); Blender's BVH exporter writes
// every joint's whole local translation into its position channels (OFFSET included, so a joint
// that does not move reads back its OFFSET every frame), which adding would count twice.
enum class BvhPositionChannels : uint8_t {
  add_to_offset,   // local translation = OFFSET + channels
  replace_offset,  // local translation = the channels, OFFSET kept on axes without a channel
};

// Forward kinematics: a joint's local translation is its OFFSET plus its position channels (on
// any joint; with replace_offset the channels instead of the OFFSET), its local rotation the
// product of its rotation channels in the listed order (channels "Zrotation Xrotation
// Yrotation" give Rz*Rx*Ry, as Blender and most tools read it); G = G_parent * R_local and
// p = p_parent + G_parent * t_local.
BvhPose bvh_global_positions(const Bvh& bvh, int64_t frame,
                             BvhPositionChannels positions = BvhPositionChannels::add_to_offset);
// Every frame.
std::vector<BvhPose> bvh_global_positions(const Bvh& bvh,
                                          BvhPositionChannels positions = BvhPositionChannels::add_to_offset);

}  // namespace teach::formats
