#include "teach/body/contact.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "teach/core/error.h"

namespace teach::body {

std::vector<char> slow_near_floor(std::span<const double> speed, std::span<const double> height, double fps,
                                  const ContactTest& test) {
  if (speed.size() != height.size()) throw Error("contact: speed and height differ in frames");
  const int64_t T = int64_t(height.size());
  const int64_t W = std::max<int64_t>(1, int64_t(std::lround(test.window_seconds * fps)));
  const auto local = window_min(height, W);
  std::vector<char> out(size_t(T), 0);
  for (int64_t t = 0; t < T; ++t) out[t] = speed[t] < test.max_speed && !(height[t] - local[size_t(t)] > test.margin);
  return out;
}

std::vector<double> window_min(std::span<const double> v, int64_t radius) {
  const int64_t T = int64_t(v.size());
  std::vector<double> out(v.size());
  std::vector<int64_t> q(v.size());  // indices whose values increase from head to tail
  int64_t head = 0, tail = 0, next = 0;
  for (int64_t t = 0; t < T; ++t) {
    for (; next <= std::min(T - 1, t + radius); ++next) {
      while (tail > head && v[size_t(q[size_t(tail - 1)])] >= v[size_t(next)]) --tail;
      q[size_t(tail++)] = next;
    }
    while (q[size_t(head)] < t - radius) ++head;
    out[size_t(t)] = v[size_t(q[size_t(head)])];
  }
  return out;
}

}  // namespace teach::body
