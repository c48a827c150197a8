// The output files of a generated motion, shared by `teach generate` and `teach render`.
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "teach/io/motion_result.h"

namespace teach::cli {

// "npz,bvh,glb" -> the set; unknown names are an error listing the known ones.
std::set<std::string> parse_formats(const std::string& list);
// Writes base.<ext> for each format (npz: the result, amass: base_amass.npz); returns the paths.
std::vector<std::string> write_exports(const io::MotionResult& m, const std::filesystem::path& base,
                                       const std::set<std::string>& formats, double bvh_scale);

}  // namespace teach::cli
