// Writing a motion in the formats the user asks for: the one dispatch over teach::Format.
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "teach/body/motion_result.h"
#include "teach/core/enums.h"

namespace teach::io {

using teach::ExportOptions;  // the public API's (teach/teach.hpp)

// teach::export_path, format_of_path and motion_bytes (teach/teach.hpp) are defined with these.
// "npz,bvh" (repeated or comma-separated) -> the formats; unknown names list the known ones.
std::set<Format> parse_formats(const std::vector<std::string>& lists);

// A BVH scale the exporters take (finite, positive), or a one-line error.
void check_bvh_scale(const ExportOptions& opt);

// Writes one file, atomically. Errors are one-line teach::Errors naming the path.
void save_motion(const std::filesystem::path& path, const body::MotionResult& m, Format f,
                 const ExportOptions& opt = {});
// export_path(base, f) for each format, in the order of teach::Format; returns the paths.
std::vector<std::filesystem::path> write_exports(const body::MotionResult& m, const std::filesystem::path& base,
                                                 const std::set<Format>& formats, const ExportOptions& opt = {});

}  // namespace teach::io
