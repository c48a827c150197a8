// The zip container of .npz files, through libzip in the teach_zip plugin (teach/core/plugin.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace teach::formats {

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
struct ZipEntry {
  std::string name;
  std::vector<uint8_t> bytes;
  bool compress = false;  // deflated, else stored
};
// Writes `members` to `path` with a fixed member time, so that equal content gives equal
// bytes; an empty list gives numpy's bare end-of-directory.
void write_zip(const std::filesystem::path& path, const std::vector<ZipEntry>& members, const std::string& label);
// A zip archive of stored (uncompressed) members in memory, every member stored whatever its
// `deflate` says, with the fixed member time (1980-01-01) the libzip backend writes; no plugin.
std::string stored_zip_bytes(const std::vector<ZipEntry>& members, const std::string& label);

// A member stored uncompressed, read in place at any offset without holding it in memory (how
// training reads a large dataset's frames; libzip seeks in stored data only). Not thread-safe.
class StoredZipMember {
 public:
  virtual ~StoredZipMember() = default;
  virtual uint64_t size() const = 0;
  // `n` bytes from `offset` into `dst`; a one-line teach::Error on a failed or short read.
  virtual void read(uint64_t offset, void* dst, uint64_t n) = 0;
};
// The member `name` when it is stored uncompressed and unencrypted; nullptr when it is absent
// or compressed. `label` names it in errors.
std::unique_ptr<StoredZipMember> open_stored_member(const std::filesystem::path& path, const std::string& name,
                                                    const std::string& label);

// What the plugin exports (teach_zip_backend_v2).
struct ZipBackend {
  decltype(&read_zip) read;
  decltype(&write_zip) write;
  decltype(&open_stored_member) open_stored;
};

}  // namespace teach::formats

extern "C" const teach::formats::ZipBackend* teach_zip_backend_v2();
