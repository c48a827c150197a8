#include "teach/core/mapped_file.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "teach/core/error.h"
#include "teach/core/input_file.h"

namespace teach {

std::shared_ptr<const MappedFile> MappedFile::open(const std::filesystem::path& path, InputKind kind) {
  return open_concatenated({path}, kind);
}

std::shared_ptr<const MappedFile> MappedFile::open_concatenated(const std::vector<std::filesystem::path>& paths,
                                                                InputKind kind,
                                                                const std::function<void(size_t)>& check_total) {
  const std::string what = input_limit(kind).what;
  std::shared_ptr<MappedFile> m(new MappedFile());
  const size_t page = size_t(::sysconf(_SC_PAGESIZE));
  std::vector<size_t> sizes;
  std::vector<std::unique_ptr<InputFile>> fds;
#ifdef __EMSCRIPTEN__
  bool mappable = false;  // its mmap has no MAP_FIXED, and a mapping of MEMFS is a copy anyway
#else
  bool mappable = true;
#endif
  for (size_t i = 0; i < paths.size(); ++i) {
    fds.push_back(std::make_unique<InputFile>(paths[i], kind));
    sizes.push_back(size_t(fds.back()->size()));
    m->size_ += sizes.back();
    if (i + 1 < paths.size() && sizes.back() % page) mappable = false;
  }
  if (check_total) check_total(m->size_);
  if (m->size_ == 0) {
    m->data_ = m->owned_.data();
    return m;
  }
  if (mappable) {
    // Reserve the whole range, then map each file at its place in it.
    const size_t total = (m->size_ + page - 1) / page * page;
    void* base = ::mmap(nullptr, total, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (base == MAP_FAILED) throw Error(what + " " + paths[0].string() + ": cannot map (" + std::strerror(errno) + ")");
    size_t off = 0;
    for (size_t i = 0; i < paths.size(); ++i) {
      if (sizes[i] == 0) continue;
      void* at = ::mmap(static_cast<char*>(base) + off, sizes[i], PROT_READ, MAP_PRIVATE | MAP_FIXED, fds[i]->fd(), 0);
      if (at == MAP_FAILED) {
        ::munmap(base, total);
        throw Error(what + " " + paths[i].string() + ": cannot map (" + std::strerror(errno) + ")");
      }
      off += sizes[i];
    }
    m->data_ = static_cast<const char*>(base);
    m->mapped_ = total;
    return m;
  }
  m->owned_.resize(m->size_);
  size_t off = 0;
  for (size_t i = 0; i < paths.size(); ++i) {
    size_t done = 0;
    while (done < sizes[i]) {
      const ssize_t n = ::read(fds[i]->fd(), m->owned_.data() + off + done, sizes[i] - done);
      if (n <= 0) throw Error(what + " " + paths[i].string() + ": read error");
      done += size_t(n);
    }
    off += sizes[i];
  }
  m->data_ = m->owned_.data();
  return m;
}

MappedFile::~MappedFile() {
  if (mapped_) ::munmap(const_cast<char*>(data_), mapped_);
}

}  // namespace teach
