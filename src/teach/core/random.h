// The noise of a sample: a stream of standard normal floats from a 64-bit seed, the same on
// every platform and standard library (splitmix64 for uniform bits, Box-Muller in double,
// both values of each pair used). teach generate --seed s draws, for each action in order
// (once for a Joint model), latent_dim values from the stream seeded with s.
#pragma once

#include <cmath>
#include <cstdint>

namespace teach {

class NormalStream {
 public:
  explicit NormalStream(uint64_t seed) : state_(seed) {}
  float next() {
    if (have_spare_) {
      have_spare_ = false;
      return float(spare_);
    }
    // u1 in (0, 1], u2 in [0, 1): 53-bit uniforms.
    const double u1 = (double(bits() >> 11) + 1.0) * 0x1.0p-53, u2 = double(bits() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 6.283185307179586476925 * u2;
    spare_ = r * std::sin(a);
    have_spare_ = true;
    return float(r * std::cos(a));
  }
  void fill(float* out, int64_t n) {
    for (int64_t i = 0; i < n; ++i) out[i] = next();
  }

 private:
  uint64_t bits() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  uint64_t state_;
  double spare_ = 0;
  bool have_spare_ = false;
};

}  // namespace teach
