// The teach_zip plugin: read_zip / write_zip / open_stored_member of teach/data/zip_archive.h on libzip.
#include <zip.h>

#include <algorithm>
#include <fstream>
#include <memory>

#include "teach/core/error.h"
#include "teach/formats/zip_archive.h"

namespace teach::formats {
namespace {

constexpr uint64_t kMaxBytes = uint64_t{1} << 32;  // one zip member

std::string error_text(int code) {
  zip_error_t ze;
  zip_error_init_with_code(&ze, code);
  std::string s = zip_error_strerror(&ze);
  zip_error_fini(&ze);
  return s;
}

struct ZipDiscard {
  void operator()(zip_t* z) const { zip_discard(z); }
};

std::vector<uint8_t> read_member(zip_t* za, zip_uint64_t index, const zip_stat_t& st, const std::string& label) {
  if (!(st.valid & ZIP_STAT_SIZE)) throw Error(label + ": zip member has no size");
  if (st.size > kMaxBytes)
    throw Error(label + ": zip member claims " + std::to_string(st.size) + " bytes (over the 4 GiB limit)");
  zip_file_t* zf = zip_fopen_index(za, index, 0);
  if (!zf) throw Error(label + ": cannot open zip member: " + zip_strerror(za));
  // Grow with what really decompresses rather than trusting the stated size up front, in steps
  // of the stated size (+1 to see the end) up to 1 MiB: small members do not pay for zero-filling
  // a whole MiB.
  std::vector<uint8_t> buf;
  const std::size_t step = std::min<std::size_t>(std::size_t(1) << 20, std::size_t(st.size) + 1);
  while (true) {
    const std::size_t old = buf.size();
    buf.resize(old + step);
    const zip_int64_t got = zip_fread(zf, buf.data() + old, step);
    if (got < 0) {
      const std::string msg = zip_file_strerror(zf);
      zip_fclose(zf);
      throw Error(label + ": corrupt zip member: " + msg);
    }
    buf.resize(old + std::size_t(got));
    if (got == 0) break;
    if (buf.size() > st.size) {
      zip_fclose(zf);
      throw Error(label + ": zip member holds more data than its header says");
    }
  }
  const int rc = zip_fclose(zf);
  if (rc != 0) throw Error(label + ": corrupt zip member: " + error_text(rc));
  if (buf.size() != st.size)
    throw Error(label + ": truncated zip member (" + std::to_string(buf.size()) + " of " + std::to_string(st.size) +
                " bytes)");
  return buf;
}

std::vector<ZipMember> read(const std::filesystem::path& path, const std::function<bool(const std::string&)>& want,
                            const std::function<std::string(const std::string&)>& label) {
  const std::string file = path.string();
  int err = 0;
  std::unique_ptr<zip_t, ZipDiscard> za(zip_open(path.c_str(), ZIP_RDONLY, &err));
  if (!za) throw Error(file + ": not a readable .npz (zip) archive: " + error_text(err));
  std::vector<ZipMember> out;
  const zip_int64_t n = zip_get_num_entries(za.get(), 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    if (zip_stat_index(za.get(), zip_uint64_t(i), 0, &st) != 0 || !(st.valid & ZIP_STAT_NAME))
      throw Error(file + ": cannot read zip entry " + std::to_string(i) + ": " + zip_strerror(za.get()));
    ZipMember m;
    m.name = st.name;
    if (!m.name.empty() && m.name.back() == '/') continue;  // a directory entry
    if (want(m.name)) {
      m.bytes = read_member(za.get(), zip_uint64_t(i), st, label(m.name));
      m.read = true;
    }
    out.push_back(std::move(m));
  }
  return out;
}

// A stored member read in place: libzip seeks in stored data (zip_fseek) without decompressing.
class LibzipStoredMember final : public StoredZipMember {
 public:
  LibzipStoredMember(std::unique_ptr<zip_t, ZipDiscard> za, zip_file_t* zf, uint64_t size, std::string label)
      : za_(std::move(za)), zf_(zf), size_(size), label_(std::move(label)) {}
  ~LibzipStoredMember() override { zip_fclose(zf_); }
  uint64_t size() const override { return size_; }
  void read(uint64_t offset, void* dst, uint64_t n) override {
    if (offset > size_ || n > size_ - offset)
      throw Error(label_ + ": read of " + std::to_string(n) + " bytes at " + std::to_string(offset) +
                  " is past the member's end (" + std::to_string(size_) + " bytes)");
    if (zip_fseek(zf_, zip_int64_t(offset), SEEK_SET) != 0)
      throw Error(label_ + ": cannot seek in the zip member: " + zip_file_strerror(zf_));
    auto* p = static_cast<uint8_t*>(dst);
    while (n > 0) {
      const zip_int64_t got = zip_fread(zf_, p, n);
      if (got <= 0) throw Error(label_ + ": truncated or unreadable zip member: " + zip_file_strerror(zf_));
      p += got, n -= uint64_t(got);
    }
  }

 private:
  std::unique_ptr<zip_t, ZipDiscard> za_;
  zip_file_t* zf_;
  uint64_t size_;
  std::string label_;
};

std::unique_ptr<StoredZipMember> open_stored(const std::filesystem::path& path, const std::string& name,
                                             const std::string& label) {
  int err = 0;
  std::unique_ptr<zip_t, ZipDiscard> za(zip_open(path.c_str(), ZIP_RDONLY, &err));
  if (!za) throw Error(path.string() + ": not a readable .npz (zip) archive: " + error_text(err));
  const zip_int64_t idx = zip_name_locate(za.get(), name.c_str(), 0);
  if (idx < 0) return nullptr;
  zip_stat_t st;
  if (zip_stat_index(za.get(), zip_uint64_t(idx), 0, &st) != 0)
    throw Error(label + ": cannot read the zip entry: " + zip_strerror(za.get()));
  const bool stored = (st.valid & ZIP_STAT_COMP_METHOD) && st.comp_method == ZIP_CM_STORE &&
                      (!(st.valid & ZIP_STAT_ENCRYPTION_METHOD) || st.encryption_method == ZIP_EM_NONE);
  if (!stored || !(st.valid & ZIP_STAT_SIZE)) return nullptr;
  if ((st.valid & ZIP_STAT_COMP_SIZE) && st.comp_size != st.size)
    throw Error(label + ": stored zip member with a compressed size unlike its size");
  zip_file_t* zf = zip_fopen_index(za.get(), zip_uint64_t(idx), 0);
  if (!zf) throw Error(label + ": cannot open zip member: " + zip_strerror(za.get()));
  return std::make_unique<LibzipStoredMember>(std::move(za), zf, st.size, label);
}

void write(const std::filesystem::path& tmp, const std::vector<ZipEntry>& members, const std::string& label) {
  if (members.empty()) {
    // libzip deletes archives without entries; numpy writes a bare end-of-central-directory.
    static const char kEmptyZip[22] = {'P', 'K', 5, 6};
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(kEmptyZip, sizeof kEmptyZip);
    f.close();
    if (!f) throw Error(label + ": cannot write " + tmp.string());
    return;
  }
  int err = 0;
  zip_t* za = zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  if (!za) throw Error(label + ": cannot create " + tmp.string() + ": " + error_text(err));
  auto fail = [&](const std::string& what) {
    const std::string msg = zip_strerror(za);
    zip_discard(za);
    throw Error(label + ": " + what + ": " + msg);
  };
  for (const auto& [member, bytes, compress] : members) {
    zip_source_t* src = zip_source_buffer(za, bytes.data(), bytes.size(), 0);
    if (!src) fail("cannot add " + member);
    const zip_int64_t idx = zip_file_add(za, member.c_str(), src, ZIP_FL_ENC_UTF_8);
    if (idx < 0) {
      zip_source_free(src);
      fail("cannot add " + member);
    }
    if (zip_set_file_compression(za, zip_uint64_t(idx), compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0) != 0)
      fail("cannot set compression of " + member);
    // A fixed member time (1980-01-01, as numpy writes) makes equal content give equal bytes.
    if (zip_file_set_mtime(za, zip_uint64_t(idx), 315532800, 0) != 0) fail("cannot set the time of " + member);
  }
  if (zip_close(za) != 0) fail("cannot write the archive");
}

constexpr ZipBackend kBackend = {&read, &write, &open_stored};

}  // namespace
}  // namespace teach::formats

extern "C" __attribute__((visibility("default"))) const teach::formats::ZipBackend* teach_zip_backend_v2() {
  return &teach::formats::kBackend;
}
