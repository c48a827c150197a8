// The zip container of .npz files, through libzip in the teach_zip plugin (teach/core/plugin.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace teach::data {

struct ZipMember {
  std::string name;
  std::vector<uint8_t> bytes;  // read only when asked for
  bool read = false;
};

// The file members of an archive in order (directory entries skipped); those for which
// want(name) is true are read, growing with what really decompresses (a member may not hold
// more or fewer bytes than its header states, nor claim over 4 GiB). `label(name)` names a
// member in errors. One-line teach::Errors.
std::vector<ZipMember> read_zip(const std::filesystem::path& path, const std::function<bool(const std::string&)>& want,
                                const std::function<std::string(const std::string&)>& label);
// Writes `members` (stored, or deflated with `compress`) to `path` with a fixed member time, so
// that equal content gives equal bytes; an empty list gives numpy's bare end-of-directory.
void write_zip(const std::filesystem::path& path,
               const std::vector<std::pair<std::string, std::vector<uint8_t>>>& members, bool compress,
               const std::string& label);

// What the plugin exports (teach_zip_backend_v1).
struct ZipBackend {
  decltype(&read_zip) read;
  decltype(&write_zip) write;
};

}  // namespace teach::data

extern "C" const teach::data::ZipBackend* teach_zip_backend_v1();
