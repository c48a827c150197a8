// Floor contact of one point, frame by frame: the test that foot grounding applies to the
// body's lowest joint (generate/grounding.h) and foot strikes to one foot (body/foot_strikes.h).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace teach::body {

struct ContactTest {
  double max_speed = 0;       // m/s
  double margin = 0;          // m above the lowest height within +-window_seconds
  double window_seconds = 1;  // on either side of the frame
};

// Per frame, 1 where the point moves slower than max_speed and is within margin of the lowest
// height over the surrounding window: speed (m/s) and height (m) per frame, sampled at fps.
std::vector<char> slow_near_floor(std::span<const double> speed, std::span<const double> height, double fps,
                                  const ContactTest& test);

// Per index t, the smallest of v[t - radius .. t + radius] (clipped at the ends), in one pass
// (a monotonic queue: each index enters and leaves it once).
std::vector<double> window_min(std::span<const double> v, int64_t radius);

}  // namespace teach::body
