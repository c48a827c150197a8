// render/yuv.h: the AVX2 path equals the scalar one byte for byte, and both follow BT.601's
// limited-range formulas (computed here in double) to within one level.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "teach/render/yuv.h"

using teach::render::bgra_to_yuv420p;
using teach::render::YuvPath;

namespace {

std::vector<uint8_t> random_frame(int W, int H, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> px(size_t(W) * size_t(H) * 4);
  for (size_t i = 0; i < px.size(); ++i) px[i] = i % 4 == 3 ? 255 : uint8_t(rng() & 255);
  return px;
}

}  // namespace

TEST(Yuv, BestPathEqualsScalarOnEveryTail) {
  // Widths around the AVX2 steps (32 luma, 16 chroma samples) leave scalar tails of every size.
  for (const int W : {2, 30, 32, 34, 64, 70, 98}) {
    const int H = 6;
    const auto px = random_frame(W, H, uint32_t(W));
    std::vector<uint8_t> a(size_t(W * H * 3 / 2)), b(a.size());
    bgra_to_yuv420p(px.data(), W, H, a.data(), YuvPath::best);
    bgra_to_yuv420p(px.data(), W, H, b.data(), YuvPath::scalar);
    EXPECT_EQ(a, b) << "width " << W;
  }
}

TEST(Yuv, FollowsBt601LimitedRange) {
  const int W = 70, H = 38;
  const auto px = random_frame(W, H, 7);
  std::vector<uint8_t> out(size_t(W * H * 3 / 2));
  bgra_to_yuv420p(px.data(), W, H, out.data());
  auto at = [&](int x, int y, int c) { return double(px[size_t((y * W + x) * 4 + c)]); };
  const double kr = 0.299, kb = 0.114, kg = 1 - kr - kb;
  int worst = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double Y = 16 + 219.0 / 255 * (kr * at(x, y, 2) + kg * at(x, y, 1) + kb * at(x, y, 0));
      worst = std::max(worst, int(std::abs(std::lround(Y) - out[size_t(y * W + x)])));
    }
  const uint8_t* U = out.data() + W * H;
  const uint8_t* V = U + (W / 2) * (H / 2);
  for (int y = 0; y < H / 2; ++y)
    for (int x = 0; x < W / 2; ++x) {
      double r = 0, g = 0, b = 0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx)
          r += at(2 * x + dx, 2 * y + dy, 2) / 4, g += at(2 * x + dx, 2 * y + dy, 1) / 4,
              b += at(2 * x + dx, 2 * y + dy, 0) / 4;
      const double luma = kr * r + kg * g + kb * b;
      const double Cb = 128 + 224.0 / 255 * (b - luma) / (2 * (1 - kb));
      const double Cr = 128 + 224.0 / 255 * (r - luma) / (2 * (1 - kr));
      worst = std::max(worst, int(std::abs(std::lround(Cb) - U[y * (W / 2) + x])));
      worst = std::max(worst, int(std::abs(std::lround(Cr) - V[y * (W / 2) + x])));
    }
  EXPECT_LE(worst, 1);
  // White and black: the ends of the limited range, chroma at its middle.
  for (const auto& [v, want] : {std::pair{uint8_t(255), uint8_t(235)}, std::pair{uint8_t(0), uint8_t(16)}}) {
    std::vector<uint8_t> flat(2 * 2 * 4, v), o(6);
    for (size_t i = 3; i < flat.size(); i += 4) flat[i] = 255;
    bgra_to_yuv420p(flat.data(), 2, 2, o.data());
    EXPECT_EQ(o[0], want);
    EXPECT_EQ(o[4], 128);
    EXPECT_EQ(o[5], 128);
  }
}
