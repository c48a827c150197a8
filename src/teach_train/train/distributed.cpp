#include "teach_train/train/distributed.h"

#include <c10/util/Logging.h>
#include <torch/torch.h>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef USE_C10D_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <cstdlib>
#include <cstring>
#include <iostream>

#include "teach/core/error.h"

namespace teach::train {
namespace {

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

int env_int(const char* name, int fallback, int lo, int hi) {
  const std::string s = env_or(name, "");
  if (s.empty()) return fallback;
  size_t used = 0;
  int v = 0;
  try {
    v = std::stoi(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || v < lo || v > hi)
    throw Error("train: " + std::string(name) + "=" + printable(s) + " is not an integer in " + std::to_string(lo) +
                ".." + std::to_string(hi));
  return v;
}

// c10d logs every failed connection attempt and broken pair on stderr (glog in Debian's
// LibTorch, c10's own logger in others); each failure here becomes one error line instead.
void quiet_c10d_logging() {
#ifdef C10_USE_GLOG
  FLAGS_minloglevel = google::GLOG_FATAL;
#else
  FLAGS_caffe2_log_level = c10::GLOG_FATAL;
#endif
}

bool is_loopback(const std::string& host) { return host == "localhost" || host.rfind("127.", 0) == 0; }

std::string seconds(std::chrono::milliseconds t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", double(t.count()) / 1000.0);
  return buf;
}

template <class Group>
void bind_calls(
    Group* g, std::function<ProcessGroup::Work(std::vector<at::Tensor>&)>& allreduce,
    std::function<ProcessGroup::Work(std::vector<at::Tensor>&)>& broadcast,
    std::function<ProcessGroup::Work(std::vector<std::vector<at::Tensor>>&, std::vector<at::Tensor>&)>& allgather) {
  allreduce = [g](std::vector<at::Tensor>& t) { return g->allreduce(t); };
  broadcast = [g](std::vector<at::Tensor>& t) { return g->broadcast(t); };
  allgather = [g](std::vector<std::vector<at::Tensor>>& out, std::vector<at::Tensor>& in) {
    return g->allgather(out, in);
  };
}

}  // namespace

WorldEnv world_from_env() {
  WorldEnv w;
  w.world_size = env_int("WORLD_SIZE", 1, 1, 65536);
  w.rank = env_int("RANK", 0, 0, 65535);
  w.local_rank = env_int("LOCAL_RANK", 0, 0, 65535);
  if (w.rank >= w.world_size)
    throw Error("train: RANK=" + std::to_string(w.rank) + " but WORLD_SIZE=" + std::to_string(w.world_size) +
                " (ranks are 0.." + std::to_string(w.world_size - 1) + ")");
  w.master_addr = env_or("MASTER_ADDR", w.master_addr);
  w.master_port = env_int("MASTER_PORT", w.master_port, 1, 65535);
  w.agent_store = env_or("TORCHELASTIC_USE_AGENT_STORE", "") == "True";
  w.restart = env_or("TORCHELASTIC_RESTART_COUNT", "0");
  return w;
}

ProcessGroup::ProcessGroup(const WorldEnv& env, bool cuda, std::chrono::milliseconds timeout)
    : rank_(env.rank),
      size_(env.world_size),
      local_rank_(env.local_rank),
      timeout_(timeout),
      // A few beats per timeout, so a silent peer is told from a slow one before it runs out.
      beat_(std::clamp(timeout / 8, std::chrono::milliseconds(100), std::chrono::milliseconds(2000))),
      where_(env.master_addr + ":" + std::to_string(env.master_port)),
      store_on_rank0_(!env.agent_store) {
  quiet_c10d_logging();
  c10d::TCPStoreOptions opts;
  opts.port = uint16_t(env.master_port);
  opts.isServer = env.rank == 0 && !env.agent_store;
  opts.numWorkers = size_t(env.world_size);
  opts.waitWorkers = false;  // checked below, with errors that say what is inconsistent
  opts.timeout = timeout;
  auto connect = [&](bool server) {
    auto o = opts;
    o.isServer = server;
    try {
      return c10::make_intrusive<c10d::PrefixStore>("teach/" + env.restart,
                                                    c10::make_intrusive<c10d::TCPStore>(env.master_addr, o));
    } catch (const std::exception&) {
      throw Error("train: rank " + std::to_string(rank_) + " cannot " +
                  (server ? "listen on " : "reach the master at ") + where_ + " within " + seconds(timeout) +
                  " (MASTER_ADDR, MASTER_PORT)");
    }
  };
  store_ = connect(opts.isServer);
  beat_store_ = connect(false);
  try {
    // Two processes given the same RANK, or ranks told different WORLD_SIZEs, would otherwise
    // wait for each other until the timeout.
    if (store_->add("rank/" + std::to_string(rank_), 1) != 1)
      throw Error("train: two processes were started with RANK=" + std::to_string(rank_));
    store_->set("world_size/" + std::to_string(rank_),
                std::vector<uint8_t>(reinterpret_cast<const uint8_t*>(&size_),
                                     reinterpret_cast<const uint8_t*>(&size_) + sizeof size_));
    const auto v = store_->get("world_size/0");
    int size0 = 0;
    if (v.size() == sizeof size0) std::memcpy(&size0, v.data(), sizeof size0);
    if (size0 != size_)
      throw Error("train: WORLD_SIZE=" + std::to_string(size_) + " on rank " + std::to_string(rank_) + " but " +
                  std::to_string(size0) + " on rank 0");
  } catch (const Error&) {
    throw;
  } catch (const std::exception&) {
    throw Error("train: rank 0 did not join through " + where_ + " within " + seconds(timeout));
  }
  beat_thread_ = std::thread([this] { heartbeat(); });
  auto pg_store = c10::make_intrusive<c10d::PrefixStore>("pg", store_);
  try {
#ifdef USE_C10D_NCCL
    if (cuda) {
      auto o = c10d::ProcessGroupNCCL::Options::create();
      o->timeout = collective_timeout();
      auto g = c10::make_intrusive<c10d::ProcessGroupNCCL>(pg_store, rank_, size_, o);
      bind_calls(g.get(), allreduce_, broadcast_, allgather_);
      pg_ = g;
      return;
    }
#endif
    if (cuda)
      throw Error("train: --device cuda with several ranks needs a LibTorch built with NCCL; this one has none");
    auto o = c10d::ProcessGroupGloo::Options::create(collective_timeout());
    // GLOO_SOCKET_IFNAME picks the interface, as in PyTorch; on one machine, loopback.
    const std::string ifname = env_or("GLOO_SOCKET_IFNAME", "");
    o->devices.push_back(!ifname.empty()                ? c10d::ProcessGroupGloo::createDeviceForInterface(ifname)
                         : is_loopback(env.master_addr) ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                                                        : c10d::ProcessGroupGloo::createDefaultDevice());
    auto g = c10::make_intrusive<c10d::ProcessGroupGloo>(pg_store, rank_, size_, o);
    bind_calls(g.get(), allreduce_, broadcast_, allgather_);
    pg_ = g;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(e);
  }
}

ProcessGroup::~ProcessGroup() {
  stop_ = true;
  if (failed_) {
    beat_thread_.detach();
    (void)pg_.release();
    (void)store_.release();
    (void)beat_store_.release();
  } else if (beat_thread_.joinable()) {
    beat_thread_.join();
  }
}

void ProcessGroup::heartbeat() {
  const std::string key = "beat/" + std::to_string(rank_);
  while (!stop_) {
    try {
      beat_store_->add(key, 1);
    } catch (const std::exception&) {
      return;  // the store is gone; the next collective reports it
    }
    for (auto t = std::chrono::milliseconds(0); t < beat_ && !stop_; t += std::chrono::milliseconds(50))
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

std::string ProcessGroup::silent_ranks() {
  auto read = [&] {
    std::vector<int64_t> n;
    for (int r = 0; r < size_; ++r) n.push_back(beat_store_->add("beat/" + std::to_string(r), 0));
    return n;
  };
  try {
    const auto before = read();
    std::this_thread::sleep_for(beat_ * 3);
    const auto after = read();
    std::string out;
    for (int r = 0; r < size_; ++r)
      if (r != rank_ && after[size_t(r)] == before[size_t(r)]) out += (out.empty() ? "" : ", ") + std::to_string(r);
    return out.empty() ? "" : "rank " + out;
  } catch (const std::exception&) {
    return store_on_rank0_ ? "rank 0 (it hosted the store)" : "the store at " + where_;
  }
}

void ProcessGroup::fail(const std::exception& e) {
  failed_ = true;
  const std::string what = e.what();
  const bool timed_out = what.find("imed out") != std::string::npos || what.find("imeout") != std::string::npos;
  std::string who = silent_ranks();
  if (who.empty()) who = "another rank";
  throw Error("train: " + who + " of " + std::to_string(size_) + " " +
              (timed_out ? "did not answer within " + seconds(timeout_) : std::string("is gone (connection lost)")) +
              "; rank " + std::to_string(rank_) + " stops");
}

ProcessGroup::Work ProcessGroup::allreduce_sum_async(at::Tensor& t) {
  std::vector<at::Tensor> v{t};
  try {
    return allreduce_(v);
  } catch (const std::exception& e) {
    fail(e);
  }
}

void ProcessGroup::wait(const Work& w) {
  try {
    w->wait(collective_timeout());
  } catch (const std::exception& e) {
    fail(e);
  }
}

void ProcessGroup::broadcast(const std::vector<at::Tensor>& tensors) {
  std::vector<at::Tensor> flat{torch::cat([&] {
    std::vector<at::Tensor> f;
    for (const auto& t : tensors) f.push_back(t.detach().reshape(-1).to(at::kFloat));  // parameters and buffers
    return f;
  }())};
  wait(broadcast_(flat));
  torch::NoGradGuard no_grad;
  int64_t at = 0;
  for (const auto& t : tensors) {
    t.copy_(flat[0].narrow(0, at, t.numel()).view(t.sizes()));
    at += t.numel();
  }
}

std::vector<at::Tensor> ProcessGroup::allgather(const at::Tensor& t) {
  std::vector<at::Tensor> in{t.contiguous()};
  std::vector<std::vector<at::Tensor>> out(1);
  for (int r = 0; r < size_; ++r) out[0].push_back(torch::empty_like(in[0]));
  wait(allgather_(out, in));
  return out[0];
}

}  // namespace teach::train
