#include "teach_train/train/launcher.h"

#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <iostream>
#include <thread>

#include "teach/core/error.h"

namespace teach::train {
namespace {

// The ranks' pids, for the signal handler (async-signal-safe: a fixed array).
constexpr int kMaxRanks = 256;
volatile pid_t g_ranks[kMaxRanks];
volatile int g_count = 0;
volatile sig_atomic_t g_interrupted = 0;

void forward_signal(int sig) {
  if (sig != SIGKILL) g_interrupted = 1;
  for (int i = 0; i < g_count; ++i)
    if (g_ranks[i] > 0) kill(g_ranks[i], sig);
}

}  // namespace

int launch_ranks(int nproc, const std::vector<std::string>& args, std::chrono::milliseconds timeout) {
  if (nproc < 1 || nproc > kMaxRanks) throw Error("train: --nproc must be 1.." + std::to_string(kMaxRanks));
  c10d::TCPStoreOptions opts;
  opts.port = 0;  // any free port
  opts.isServer = true;
  opts.numWorkers = size_t(nproc);
  opts.waitWorkers = false;
  opts.timeout = timeout;
  c10d::TCPStore store("127.0.0.1", opts);
  // The cores are shared: each rank gets its part unless TEACH_THREADS says otherwise.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::string threads = std::getenv("TEACH_THREADS") ? std::getenv("TEACH_THREADS")
                                                           : std::to_string(std::max(1u, cores / unsigned(nproc)));
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  struct sigaction sa {};
  sa.sa_handler = forward_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::vector<pid_t> pids;
  for (int r = 0; r < nproc; ++r) {
    const pid_t pid = fork();
    if (pid < 0) {
      forward_signal(SIGTERM);
      throw Error("train: cannot start rank " + std::to_string(r) + ": " + std::strerror(errno));
    }
    if (pid == 0) {
      signal(SIGINT, SIG_DFL);
      signal(SIGTERM, SIG_DFL);
      setenv("RANK", std::to_string(r).c_str(), 1);
      setenv("LOCAL_RANK", std::to_string(r).c_str(), 1);
      setenv("WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      setenv("MASTER_ADDR", "127.0.0.1", 1);
      setenv("MASTER_PORT", std::to_string(store.getPort()).c_str(), 1);
      setenv("TORCHELASTIC_USE_AGENT_STORE", "True", 1);
      setenv("TEACH_THREADS", threads.c_str(), 1);
      execv("/proc/self/exe", argv.data());
      _exit(127);
    }
    pids.push_back(pid);
    g_ranks[r] = pid;
    g_count = r + 1;
  }
  int code = 0, running = nproc;
  std::chrono::steady_clock::time_point deadline{};
  while (running > 0) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, deadline == std::chrono::steady_clock::time_point{} ? 0 : WNOHANG);
    if (pid < 0 && errno == EINTR) continue;
    if (pid < 0) break;
    if (pid == 0) {
      if (std::chrono::steady_clock::now() > deadline) forward_signal(SIGKILL);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    const int r = int(std::find(pids.begin(), pids.end(), pid) - pids.begin());
    if (r >= nproc) continue;
    g_ranks[r] = 0;
    --running;
    const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (rc == 0 || code != 0) continue;
    code = rc;
    // An exit code means the rank said why; a signal is said here.
    if (WIFSIGNALED(status) && !g_interrupted)
      std::cerr << "train: rank " << r << " was killed by signal " << WTERMSIG(status) << " ("
                << strsignal(WTERMSIG(status)) << ")\n";
    deadline = std::chrono::steady_clock::now() + timeout + std::chrono::seconds(5);
  }
  return g_interrupted ? 130 : code;
}

}  // namespace teach::train
