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
  std::vector<char> out(size_t(T), 0);
  for (int64_t t = 0; t < T; ++t) {
    double local = height[t];
    for (int64_t s = std::max<int64_t>(0, t - W); s <= std::min<int64_t>(T - 1, t + W); ++s)
      local = std::min(local, height[s]);
    out[t] = speed[t] < test.max_speed && !(height[t] - local > test.margin);
  }
  return out;
}

}  // namespace teach::body
