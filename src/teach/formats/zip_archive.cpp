#include "teach/formats/zip_archive.h"

#include "teach/core/plugin.h"

namespace teach::formats {
namespace {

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

}  // namespace teach::formats
