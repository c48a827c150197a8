// Data-parallel ranks over PyTorch's c10d: the world read from torchrun's variables, the
// store, and the process group (Gloo on CPU, NCCL for CUDA where this LibTorch has it). A
// collective that fails because a peer died or hung ends in one error naming that rank.
#pragma once

#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>
#include <torch/csrc/distributed/c10d/Work.hpp>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace teach::train {

// RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT as torchrun sets them (all absent:
// one rank). agent_store: TORCHELASTIC_USE_AGENT_STORE=True, the launcher hosts the store.
struct WorldEnv {
  int rank = 0, world_size = 1, local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  bool agent_store = false;
  std::string restart;  // TORCHELASTIC_RESTART_COUNT: keys of an earlier attempt stay apart
};
WorldEnv world_from_env();

class ProcessGroup {
 public:
  // Connects to the store (rank 0 hosts it unless agent_store) and the other ranks, each
  // within `timeout`, which also bounds every collective.
  // `cuda`: the ranks train on GPUs (NCCL).
  ProcessGroup(const WorldEnv& env, bool cuda, std::chrono::milliseconds timeout);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  int local_rank() const { return local_rank_; }

  using Work = c10::intrusive_ptr<c10d::Work>;
  // In place; sums over the ranks (Gloo has no average).
  Work allreduce_sum_async(at::Tensor& t);
  void wait(const Work& w);
  void allreduce_sum(at::Tensor& t) { wait(allreduce_sum_async(t)); }
  // Rank 0's values into every rank's tensors, in place (one flat message).
  void broadcast(const std::vector<at::Tensor>& tensors);
  // Every rank's `t` (same shape on all ranks), in rank order.
  std::vector<at::Tensor> allgather(const at::Tensor& t);

 private:
  [[noreturn]] void fail(const std::exception& e);
  std::string silent_ranks();  // the peers whose heartbeat stopped (takes 3 beats)
  // What a collective may take, so that it and the look for the silent rank fit in the timeout.
  std::chrono::milliseconds collective_timeout() const { return timeout_ - 3 * beat_; }
  void heartbeat();

  int rank_ = 0, size_ = 1, local_rank_ = 0;
  std::chrono::milliseconds timeout_, beat_;
  std::string where_;  // MASTER_ADDR:MASTER_PORT, for the errors
  bool store_on_rank0_ = true;
  c10::intrusive_ptr<c10d::Store> store_, beat_store_;
  // The Gloo or NCCL group (a ProcessGroup in LibTorch 1.x, a Backend in 2.x: the calls below
  // hide which), left alive after a failure: its destructor would wait on the dead peer.
  c10::intrusive_ptr<c10::intrusive_ptr_target> pg_;
  std::function<Work(std::vector<at::Tensor>&)> allreduce_;
  std::function<Work(std::vector<at::Tensor>&)> broadcast_;
  std::function<Work(std::vector<std::vector<at::Tensor>>&, std::vector<at::Tensor>&)> allgather_;
  std::atomic<bool> stop_{false}, failed_{false};
  std::thread beat_thread_;
};

}  // namespace teach::train
