#include "teach/formats/zip_archive.h"

#include <array>
#include <cstdint>

#include "teach/core/error.h"

#include "teach/core/plugin.h"

namespace teach::formats {
namespace {

uint32_t crc32(const uint8_t* p, size_t n) {
  static const auto table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void u16(std::string& s, uint32_t v) { s.push_back(char(v & 0xFF)), s.push_back(char((v >> 8) & 0xFF)); }
void u32(std::string& s, uint32_t v) { u16(s, v & 0xFFFF), u16(s, v >> 16); }

// 1980-01-01 00:00 in DOS time and date.
constexpr uint32_t kDosTime = 0, kDosDate = (0 << 9) | (1 << 5) | 1;

const ZipBackend& backend() {
#if TEACH_PLUGINS
  static const ZipBackend* b = reinterpret_cast<const ZipBackend* (*)()>(
      plugin_symbol("teach_zip", "teach_zip_backend_v2", ".npz files, needs libzip"))();
#else
  static const ZipBackend* b = teach_zip_backend_v2();
#endif
  return *b;
}

}  // namespace

std::vector<ZipMember> read_zip(const std::filesystem::path& path, const std::function<bool(const std::string&)>& want,
                                const std::function<std::string(const std::string&)>& label) {
  return backend().read(path, want, label);
}

void write_zip(const std::filesystem::path& path, const std::vector<ZipEntry>& members, const std::string& label) {
  backend().write(path, members, label);
}

std::unique_ptr<StoredZipMember> open_stored_member(const std::filesystem::path& path, const std::string& name,
                                                    const std::string& label) {
  return backend().open_stored(path, name, label);
}

std::string stored_zip_bytes(const std::vector<ZipEntry>& members, const std::string& label) {
  std::string out, central;
  for (const auto& [name, bytes, deflate] : members) {
    if (bytes.size() >= 0xFFFFFFFFu || out.size() >= 0xFFFFFFFFu) throw Error(label + ": too large for a zip archive");
    const uint32_t crc = crc32(bytes.data(), bytes.size()), size = uint32_t(bytes.size()), at = uint32_t(out.size());
    u32(out, 0x04034b50), u16(out, 20), u16(out, 0), u16(out, 0), u16(out, kDosTime), u16(out, kDosDate);
    u32(out, crc), u32(out, size), u32(out, size), u16(out, uint32_t(name.size())), u16(out, 0);
    out += name;
    out.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    u32(central, 0x02014b50), u16(central, 20), u16(central, 20), u16(central, 0), u16(central, 0);
    u16(central, kDosTime), u16(central, kDosDate), u32(central, crc), u32(central, size), u32(central, size);
    u16(central, uint32_t(name.size())), u16(central, 0), u16(central, 0), u16(central, 0), u16(central, 0);
    u32(central, 0), u32(central, at);
    central += name;
  }
  const uint32_t cd_at = uint32_t(out.size()), n = uint32_t(members.size());
  out += central;
  u32(out, 0x06054b50), u16(out, 0), u16(out, 0), u16(out, n), u16(out, n), u32(out, uint32_t(central.size()));
  u32(out, cd_at), u16(out, 0);
  return out;
}

}  // namespace teach::formats
