#include "teach/core/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "teach/core/error.h"

namespace teach {
namespace {

constexpr uint64_t KiB = 1024, MiB = KiB * 1024, GiB = MiB * 1024;

// Limits fit the largest real file of each kind with a wide margin (docs/INPUTS.md): a prompt
// file of 4 MiB holds 100,000 actions, far past the longest motion generate accepts; the
// largest CMU BVH clip is under 40 MB; BABEL's train json is about 100 MB; a dataset of all
// of BABEL about 3 GB.
constexpr InputLimit kLimits[] = {
    {"prompt file", 4 * MiB, true},         // prompts
    {"label table", 16 * MiB, true},        // label_table
    {"config", 4 * MiB, true},              // config
    {"rig map", 4 * MiB, true},             // rig_map
    {"statistics file", 4 * MiB, true},     // statistics
    {"text encoder file", 64 * MiB, true},  // text_encoder
    {"viewer asset", 16 * MiB, true},       // viewer_asset
    {"training log", 256 * MiB, true},      // run_log
    {"BVH file", 256 * MiB, true},          // bvh
    {"BABEL json", 1 * GiB, true},          // babel_json
    {"NumPy file", 64 * GiB, false},        // numpy
    {"model file", 2 * GiB, false},         // model
    {"weight shard", 1 * GiB, false},       // weight_shard
    {"LibTorch archive", 2 * GiB, false},   // checkpoint
    {"PyTorch archive", 4 * GiB, false},    // torch_archive
};
static_assert(std::size(kLimits) == size_t(InputKind::torch_archive) + 1);

const char* file_type(mode_t m) {
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISDIR(m)) return "a directory";
  if (S_ISSOCK(m)) return "a socket";
  return "not a plain file";
}

std::string where(const std::filesystem::path& path, const InputLimit& lim) {
  return std::string(lim.what) + (path == "-" ? std::string(" on standard input") : " " + path.string());
}

// `bytes` < 0: the size is not known (standard input), only that it is over.
[[noreturn]] void over_limit(const std::string& at, int64_t bytes, const InputLimit& lim) {
  throw Error(at + ": " + (bytes < 0 ? std::string() : std::to_string(bytes) + " bytes, ") + "over the " +
              byte_size_text(lim.max_bytes) + " limit for a " + lim.what);
}

// Checks text[from, end) for invalid UTF-8 or NUL bytes and returns where checking stopped: a
// sequence cut by the end of a chunk is checked with the next one (all of it when `final`).
// `line` counts the newlines passed.
size_t check_utf8(std::string_view text, size_t from, bool final, int64_t& line, std::string& problem) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  size_t i = from;
  while (i < n) {
    const unsigned char c = s[i];
    if (c == '\n') ++line;
    if (c == 0) {
      problem = "line " + std::to_string(line) + ": a NUL byte (not a text file?)";
      return i;
    }
    if (c < 0x80) {
      ++i;
      continue;
    }
    // Lead byte: how many continuation bytes follow and the range of the first one (RFC 3629).
    int more = 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c >= 0xC2 && c <= 0xDF) {
      more = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      more = 2;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      more = 3;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    }
    bool ok = more > 0;
    if (ok && i + size_t(more) >= n && !final) return i;  // the rest comes with the next chunk
    for (int k = 1; ok && k <= more; ++k) {
      if (i + size_t(k) >= n) {
        ok = false;
        break;
      }
      const unsigned char b = s[i + size_t(k)];
      ok = k == 1 ? b >= lo && b <= hi : b >= 0x80 && b <= 0xBF;
    }
    if (!ok) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", c);
      problem = "line " + std::to_string(line) + ": invalid UTF-8 (byte " + hex + "; not a text file?)";
      return i;
    }
    i += size_t(more) + 1;
  }
  return i;
}

}  // namespace

const InputLimit& input_limit(InputKind kind) { return kLimits[size_t(kind)]; }

std::string byte_size_text(uint64_t bytes) {
  if (bytes >= GiB && bytes % GiB == 0) return std::to_string(bytes / GiB) + " GiB";
  if (bytes >= MiB && bytes % MiB == 0) return std::to_string(bytes / MiB) + " MiB";
  if (bytes >= KiB && bytes % KiB == 0) return std::to_string(bytes / KiB) + " KiB";
  return std::to_string(bytes) + " bytes";
}

InputFile::InputFile(const std::filesystem::path& path, InputKind kind) {
  const InputLimit& lim = input_limit(kind);
  const std::string at = where(path, lim);
  // O_NONBLOCK: opening a FIFO that has no writer returns at once instead of waiting for one.
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd_ < 0) throw Error(at + ": cannot open (" + std::strerror(errno) + ")");
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int e = errno;
    ::close(fd_);
    throw Error(at + ": cannot read (" + std::strerror(e) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw Error(at + ": " + file_type(st.st_mode) + ", not a regular file");
  }
  size_ = uint64_t(st.st_size);
  if (size_ > lim.max_bytes) {
    ::close(fd_);
    over_limit(at, int64_t(size_), lim);
  }
  // Reads from here on may block like any regular file's (they do not wait for a writer).
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) & ~O_NONBLOCK);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

void check_input_file(const std::filesystem::path& path, InputKind kind) { InputFile f(path, kind); }

std::string read_input(const std::filesystem::path& path, InputKind kind) {
  const InputLimit& lim = input_limit(kind);
  const std::string at = where(path, lim);
  const bool stdin_input = path == "-";
  std::unique_ptr<InputFile> file;
  int fd = STDIN_FILENO;
  if (!stdin_input) {
    file = std::make_unique<InputFile>(path, kind);
    fd = file->fd();
  }
  // Chunks of 1 MiB, checked as they arrive: random bytes fail within the first chunk, however
  // large the file.
  constexpr size_t kChunk = size_t(MiB);
  std::string out;
  if (file) out.reserve(size_t(file->size()));
  size_t checked = 0;
  int64_t line = 1;
  std::string problem;
  while (true) {
    const size_t have = out.size();
    const size_t want = std::min<uint64_t>(kChunk, lim.max_bytes + 1 - have);
    out.resize(have + want);
    const ssize_t n = ::read(fd, out.data() + have, want);
    if (n < 0) {
      if (errno == EINTR) {
        out.resize(have);
        continue;
      }
      throw Error(at + ": read error (" + std::strerror(errno) + ")");
    }
    out.resize(have + size_t(n));
    if (out.size() > lim.max_bytes) over_limit(at, -1, lim);  // standard input, or a file that grew
    const bool eof = n == 0;
    if (lim.text) {
      checked = check_utf8(out, checked, eof, line, problem);
      if (!problem.empty()) throw Error(at + ": " + problem);
    }
    if (eof) break;
  }
  return out;
}

}  // namespace teach
