// Files the product writes appear whole or not at all: data goes to a temp file in the same
// directory, is flushed, then renamed over the target. On failure the temp file is removed
// and a previous file at the target stays intact; after a kill, the next write of the same
// target removes the orphaned temp file.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string_view>

namespace teach {

// Writes `bytes` to `path` atomically; throws teach::Error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Lets `fill` write into the temp file at `tmp_path` by itself (for libraries that want a
// path, e.g. libzip), then renames it over `path`. `fill` must throw on failure.
void write_file_atomic_via(const std::filesystem::path& path,
                           const std::function<void(const std::filesystem::path& tmp_path)>& fill);

// The temp path used for `path`: same directory, hidden, unique per process:
// "<dir>/.<name>.tmp.<pid>.<counter>".
std::filesystem::path temp_path_for(const std::filesystem::path& path);

// A writer killed outright (SIGKILL, power loss) leaves its temp file behind; the target
// itself is untouched. Every write of `path` first removes the temp files of `path` whose
// writer process no longer exists (returns how many); those of live processes stay.
int remove_stale_temps(const std::filesystem::path& path);

}  // namespace teach
