#include <gtest/gtest.h>

#include <vector>

#include "teach/body/contact.h"
#include "teach/core/error.h"

using namespace teach;

TEST(Contact, SlowFramesNearTheLocalFloor) {
  // 10 frames at 10 fps, window 0.2 s = 2 frames either side, margin 3 cm, 0.5 m/s.
  const std::vector<double> speed = {0, 0, 0, 0, 0, 0, 0.9, 0, 0, 0};
  const std::vector<double> height = {0.10, 0.10, 0.12, 0.20, 0.12, 0.10, 0.10, 0.10, 0.125, 0.135};
  const auto c = body::slow_near_floor(speed, height, 10, {0.5, 0.03, 0.2});
  // Frame 3 stands 10 cm over its window's floor; frame 6 is fast; frame 9 is 3.5 cm over frame
  // 7's 0.10; frame 8 is 2.5 cm over it: contact.
  EXPECT_EQ(c, (std::vector<char>{1, 1, 1, 0, 1, 1, 0, 1, 1, 0}));
  EXPECT_THROW(body::slow_near_floor(speed, std::vector<double>(9, 0.1), 10, {}), Error);
}

TEST(Contact, WindowMinEqualsTheDirectMinimum) {
  // Random values with repeats, every radius from 0 to past the length.
  std::vector<double> v;
  uint64_t x = 12345;
  for (int i = 0; i < 97; ++i) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    v.push_back(double((x >> 40) % 13) - 6.0);
  }
  for (int64_t radius : {0, 1, 2, 7, 30, 96, 200}) {
    const auto got = body::window_min(v, radius);
    ASSERT_EQ(got.size(), v.size());
    for (int64_t t = 0; t < int64_t(v.size()); ++t) {
      double want = v[size_t(t)];
      for (int64_t s = std::max<int64_t>(0, t - radius); s <= std::min<int64_t>(int64_t(v.size()) - 1, t + radius); ++s)
        want = std::min(want, v[size_t(s)]);
      EXPECT_EQ(got[size_t(t)], want) << "radius " << radius << " index " << t;
    }
  }
  EXPECT_TRUE(body::window_min({}, 3).empty());
}
