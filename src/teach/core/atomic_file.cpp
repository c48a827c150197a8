#include "teach/core/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

#include "teach/core/error.h"

namespace teach {

std::filesystem::path temp_path_for(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  auto name = "." + path.filename().string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return path.parent_path() / name;
}

int remove_stale_temps(const std::filesystem::path& path) {
  const std::string prefix = "." + path.filename().string() + ".tmp.";
  const auto dir = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  int removed = 0;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    // The rest must be "<pid>.<counter>", both decimal.
    const std::string rest = name.substr(prefix.size());
    const auto dot = rest.find('.');
    if (dot == 0 || dot == std::string::npos || dot + 1 == rest.size() ||
        rest.find_first_not_of("0123456789.") != std::string::npos || rest.find('.', dot + 1) != std::string::npos)
      continue;
    const long pid = std::strtol(rest.substr(0, dot).c_str(), nullptr, 10);
    if (pid <= 0 || pid == long(::getpid())) continue;
    // Only a writer that no longer exists; a live one (or a reused pid) keeps its file.
    if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code rec;
    if (std::filesystem::remove(it->path(), rec)) ++removed;
  }
  return removed;
}

void write_file_atomic_via(const std::filesystem::path& path,
                           const std::function<void(const std::filesystem::path&)>& fill) {
  if (path.filename().empty()) throw Error("write: '" + path.string() + "' is not a file path");
  remove_stale_temps(path);
  const auto tmp = temp_path_for(path);
  try {
    fill(tmp);
    // fsync so that a crash after the rename cannot leave an empty file behind.
    int fd = ::open(tmp.c_str(), O_RDONLY);
    if (fd < 0) throw Error("write: " + tmp.string() + ": " + std::strerror(errno));
    ::fsync(fd);
    ::close(fd);
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw Error("write: cannot rename onto " + path.string() + ": " + ec.message());
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  write_file_atomic_via(path, [&](const std::filesystem::path& tmp) {
    int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw Error("write: cannot create " + tmp.string() + ": " + std::strerror(errno));
    size_t done = 0;
    while (done < bytes.size()) {
      ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0) {
        if (errno == EINTR) continue;
        std::string msg = std::strerror(errno);
        ::close(fd);
        throw Error("write: " + path.string() + ": " + msg);
      }
      done += static_cast<size_t>(n);
    }
    if (::close(fd) != 0) throw Error("write: " + path.string() + ": " + std::strerror(errno));
  });
}

}  // namespace teach
