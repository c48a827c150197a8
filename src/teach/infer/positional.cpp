#include "teach/infer/positional.h"

#include <cmath>

#include "teach/core/error.h"

namespace teach::infer {

PositionalTable::PositionalTable(int64_t d, int64_t max_len) : d_(d), max_len_(max_len) {
  table_.reserve(size_t(d * max_len));
}

const float* PositionalTable::rows(int64_t n) const {
  if (n > max_len_)
    throw Error("positional encoding: sequence of " + std::to_string(n) + " exceeds " + std::to_string(max_len_));
  std::lock_guard<std::mutex> lock(mu_);
  if (n > filled_) {
    // As torch: div = exp(arange(0, d, 2) * (-ln(10000) / d)) and t * div in float32.
    const float c = float(-std::log(10000.0) / double(d_));
    table_.resize(size_t(n * d_));
    for (int64_t t = filled_; t < n; ++t) {
      float* row = table_.data() + t * d_;
      for (int64_t i = 0; i < d_; i += 2) {
        const float div = std::exp(float(i) * c);
        const float a = float(t) * div;
        row[i] = std::sin(a);
        if (i + 1 < d_) row[i + 1] = std::cos(a);
      }
    }
    filled_ = n;
  }
  return table_.data();
}

}  // namespace teach::infer
