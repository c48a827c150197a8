// TEACH's sinusoidal positional encoding (TEMOS's PositionalEncoding: pe[t, 2i] =
// sin(t * exp(2i * -ln(10000) / d)), pe[t, 2i + 1] = cos(...), max_len 5000), computed in
// float32 the way torch builds its buffer, rows on demand and kept for later calls.
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

namespace teach::infer {

class PositionalTable {
 public:
  explicit PositionalTable(int64_t d, int64_t max_len = 5000);
  // Rows 0 .. n-1 (n <= max_len), each of d floats; the pointer stays valid.
  const float* rows(int64_t n) const;
  int64_t max_len() const { return max_len_; }
  int64_t dim() const { return d_; }

 private:
  int64_t d_, max_len_;
  mutable std::mutex mu_;
  mutable std::vector<float> table_;  // reserved for max_len rows up front, so growing never moves it
  mutable int64_t filled_ = 0;
};

}  // namespace teach::infer
