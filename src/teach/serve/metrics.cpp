#include "teach/serve/metrics.h"

#include <cstdio>

namespace teach::serve {

void Metrics::observe(int status, double seconds) {
  std::lock_guard lock(mu_);
  ++by_status_[status];
  for (size_t i = 0; i < kBuckets.size(); ++i)
    if (seconds <= kBuckets[i]) ++buckets_[i];
  ++count_;
  sum_ += seconds;
}

std::string Metrics::text(int queued, int busy) const {
  std::lock_guard lock(mu_);
  std::string s;
  char line[160];
  s += "# HELP teach_requests_total HTTP responses sent, by status.\n# TYPE teach_requests_total counter\n";
  for (const auto& [status, n] : by_status_) {
    std::snprintf(line, sizeof line, "teach_requests_total{status=\"%d\"} %llu\n", status,
                  static_cast<unsigned long long>(n));
    s += line;
  }
  s += "# HELP teach_request_seconds Time from the request's arrival to its response.\n"
       "# TYPE teach_request_seconds histogram\n";
  for (size_t i = 0; i < kBuckets.size(); ++i) {
    std::snprintf(line, sizeof line, "teach_request_seconds_bucket{le=\"%g\"} %llu\n", kBuckets[i],
                  static_cast<unsigned long long>(buckets_[i]));
    s += line;
  }
  std::snprintf(line, sizeof line, "teach_request_seconds_bucket{le=\"+Inf\"} %llu\n",
                static_cast<unsigned long long>(count_));
  s += line;
  std::snprintf(line, sizeof line, "teach_request_seconds_sum %.6f\nteach_request_seconds_count %llu\n", sum_,
                static_cast<unsigned long long>(count_));
  s += line;
  std::snprintf(line, sizeof line,
                "# HELP teach_queue_depth Generate requests waiting for a worker.\n# TYPE teach_queue_depth gauge\n"
                "teach_queue_depth %d\n",
                queued);
  s += line;
  std::snprintf(line, sizeof line,
                "# HELP teach_generations_in_progress Generations running now.\n"
                "# TYPE teach_generations_in_progress gauge\nteach_generations_in_progress %d\n",
                busy);
  s += line;
  return s;
}

}  // namespace teach::serve
