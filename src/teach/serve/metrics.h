// Counters of teach serve in Prometheus' text format (GET /metrics): requests by status, a
// latency histogram, the queue's depth and the generations in progress.
#pragma once

#include <array>
#include <atomic>
#include <map>
#include <mutex>
#include <string>

namespace teach::serve {

class Metrics {
 public:
  void observe(int status, double seconds);
  // `queued`, `busy`: the admission's state at the time of the scrape.
  std::string text(int queued, int busy) const;

 private:
  static constexpr std::array<double, 11> kBuckets = {0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};
  mutable std::mutex mu_;
  std::map<int, uint64_t> by_status_;
  std::array<uint64_t, kBuckets.size()> buckets_{};  // cumulative, as Prometheus wants them
  uint64_t count_ = 0;
  double sum_ = 0;
};

}  // namespace teach::serve
