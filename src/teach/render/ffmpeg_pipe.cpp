#include "teach/render/ffmpeg_pipe.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "teach/core/error.h"

namespace teach::render {
namespace {

std::string first_line(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::string line;
  while (std::getline(f, line))
    if (!line.empty()) return line;
  return "";
}

}  // namespace

TempFileGuard::~TempFileGuard() {
  std::error_code ec;
  if (!p.empty()) std::filesystem::remove(p, ec);
}

void run_ffmpeg(const std::string& ffmpeg, const std::vector<std::string>& args,
                const std::function<void(const Sink&)>& feed, const std::string& what) {
  char log_tmpl[] = "/tmp/teach-ffmpeg-XXXXXX";
  const int log_fd = ::mkstemp(log_tmpl);
  if (log_fd < 0) throw Error(std::string("render: cannot create a log file: ") + std::strerror(errno));
  TempFileGuard log_guard{log_tmpl};
  int pipe_fd[2];
  if (::pipe2(pipe_fd, O_CLOEXEC) != 0) {
    ::close(log_fd);
    throw Error(std::string("render: pipe: ") + std::strerror(errno));
  }
#ifdef F_SETPIPE_SZ
  // Room for two frames (the default 64 KiB holds a seventh of one): writer and ffmpeg then wake
  // each other per frame rather than per 64 KiB. Best effort (capped by fs.pipe-max-size).
  (void)::fcntl(pipe_fd[1], F_SETPIPE_SZ, 1 << 20);
#endif
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, pipe_fd[0], 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, log_fd, 2);
  std::vector<std::string> argv_s = {ffmpeg};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, ffmpeg.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(pipe_fd[0]);
  ::close(log_fd);
  if (rc != 0) {
    ::close(pipe_fd[1]);
    if (rc == ENOENT)
      throw Error("render: ffmpeg not found ('" + ffmpeg + "'); install Debian's ffmpeg (scripts/setup.sh)");
    throw Error("render: cannot run " + ffmpeg + ": " + std::strerror(rc));
  }

  // A write to a pipe whose reader died raises SIGPIPE: block it here, take EPIPE instead and
  // consume the pending signal before unblocking.
  sigset_t pipe_set, old_set;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  bool broken = false;
  std::string failure;
  try {
    feed([&](const uint8_t* data, size_t size) {
      size_t done = 0;
      while (done < size) {
        const ssize_t w = ::write(pipe_fd[1], data + done, size - done);
        if (w < 0) {
          if (errno == EINTR) continue;
          broken = true;
          return false;
        }
        done += size_t(w);
      }
      return true;
    });
  } catch (const std::exception& e) {
    failure = e.what();
  }
  ::close(pipe_fd[1]);
  if (broken) {
    const timespec zero{0, 0};
    sigtimedwait(&pipe_set, nullptr, &zero);
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!failure.empty()) throw Error(failure);
  const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!ok || broken) {
    std::string why = first_line(log_tmpl);
    if (why.empty())
      why = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status)) : "killed by a signal";
    throw Error("render: ffmpeg failed " + what + ": " + why);
  }
}

}  // namespace teach::render
