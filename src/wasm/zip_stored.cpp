// The zip backend of the WebAssembly build (teach/formats/zip_archive.h), where libzip is not
// available: it writes stored (uncompressed) archives (formats::stored_zip_bytes), which is what
// result .npz files are; it reads none.
#include <fstream>

#include "teach/core/error.h"
#include "teach/formats/zip_archive.h"

namespace teach::formats {
namespace {

std::vector<ZipMember> read_stored(const std::filesystem::path& path, const std::function<bool(const std::string&)>&,
                                   const std::function<std::string(const std::string&)>&) {
  throw Error(path.string() + ": reading zip archives is not available in the WebAssembly build");
}

std::unique_ptr<StoredZipMember> open_stored(const std::filesystem::path& path, const std::string&,
                                             const std::string&) {
  throw Error(path.string() + ": reading zip archives is not available in the WebAssembly build");
}

// Every member is stored, even one asked to be deflated (this build has no deflate).
void write_stored(const std::filesystem::path& path, const std::vector<ZipEntry>& members, const std::string& label) {
  const std::string out = stored_zip_bytes(members, label);
  std::ofstream f(path, std::ios::binary);
  f.write(out.data(), std::streamsize(out.size()));
  if (!f) throw Error(label + ": cannot write " + path.string());
}

const ZipBackend kBackend = {&read_stored, &write_stored, &open_stored};

}  // namespace
}  // namespace teach::formats

extern "C" const teach::formats::ZipBackend* teach_zip_backend_v2() { return &teach::formats::kBackend; }
