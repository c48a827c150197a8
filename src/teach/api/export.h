// Writing a motion in the formats the user asks for: the one dispatch over teach::Format.
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "teach/body/motion_result.h"
#include "teach/core/enums.h"

namespace teach::io {

struct ExportOptions {
  double bvh_scale = 1.0;  // BVH units per metre (1: metres, 100: centimetres)
  int video_width = 640, video_height = 480;
  bool video_progress = false;  // MP4/GIF: a progress bar on stderr when it is a terminal
};

// The file a format writes for `base` (base.npz, base_amass.npz, base.bvh, ...).
std::filesystem::path export_path(const std::filesystem::path& base, Format f);
// The format a file name asks for by its extension ("x_amass.npz" is amass); an error otherwise.
Format format_of_path(const std::filesystem::path& path);
// "npz,bvh" (repeated or comma-separated) -> the formats; unknown names list the known ones.
std::set<Format> parse_formats(const std::vector<std::string>& lists);

// Writes one file, atomically. Errors are one-line teach::Errors naming the path.
void save_motion(const std::filesystem::path& path, const body::MotionResult& m, Format f,
                 const ExportOptions& opt = {});
// The bytes save_motion writes, for the formats that are not videos (teach serve's responses);
// npz and amass pass through a temp file of this process, since libzip writes to a path.
std::string motion_bytes(const body::MotionResult& m, Format f, const ExportOptions& opt = {});
// export_path(base, f) for each format, in the order of teach::Format; returns the paths.
std::vector<std::filesystem::path> write_exports(const body::MotionResult& m, const std::filesystem::path& base,
                                                 const std::set<Format>& formats, const ExportOptions& opt = {});

}  // namespace teach::io
