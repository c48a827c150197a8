// Self-attention of the inference path (teach/infer/attention.h) against a double-precision
// reference: heads of several widths (whole and partial panels), batches of sequences with
// different valid lengths (keys beyond a length are not attended), q scaling.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "teach/infer/attention.h"
#include "teach/infer/kernels.h"

using namespace teach::infer;

namespace {

std::vector<float> randn(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> d;
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

// out[b, s, h*hd + c] = sum_t softmax_t(q_s . k_t * scale) v_t over t < len_b.
std::vector<double> reference(const std::vector<float>& qkv, int64_t B, int64_t S, const std::vector<int64_t>& len,
                              int64_t D, int64_t H, double scale) {
  const int64_t hd = D / H, ld = 3 * D;
  std::vector<double> out(size_t(B * S * D));
  for (int64_t b = 0; b < B; ++b)
    for (int64_t h = 0; h < H; ++h)
      for (int64_t s = 0; s < S; ++s) {
        std::vector<double> w(static_cast<size_t>(len[b]));  // (clang reads size_t(len[b]) as a declaration)
        double m = -INFINITY, z = 0;
        for (int64_t t = 0; t < len[b]; ++t) {
          double d = 0;
          for (int64_t c = 0; c < hd; ++c)
            d += double(float(qkv[(b * S + s) * ld + h * hd + c] * float(scale))) *
                 qkv[(b * S + t) * ld + D + h * hd + c];
          w[t] = d, m = std::max(m, d);
        }
        for (auto& x : w) z += x = std::exp(x - m);
        for (int64_t c = 0; c < hd; ++c) {
          double acc = 0;
          for (int64_t t = 0; t < len[b]; ++t) acc += w[t] / z * qkv[(b * S + t) * ld + 2 * D + h * hd + c];
          out[(b * S + s) * D + h * hd + c] = acc;
        }
      }
  return out;
}

}  // namespace

TEST(SelfAttention, MatchesDoubleReference) {
  struct Case {
    int64_t B, S, D, H;
    std::vector<int64_t> len;
  };
  const std::vector<Case> cases = {{1, 1, 8, 2, {1}},
                                   {1, 7, 24, 2, {7}},
                                   {1, 70, 128, 4, {70}},
                                   {2, 33, 64, 2, {33, 5}},
                                   {3, 130, 256, 4, {130, 64, 1}},
                                   {1, 200, 48, 1, {200}}};
  for (const auto* table : available_kernels()) {
    use_kernels(table->name);
    for (const auto& c : cases)
      for (int threads : {1, 2}) {
        auto qkv = randn(size_t(c.B * c.S * 3 * c.D), uint64_t(c.S * 7 + c.D));
        const double scale = 1.0 / std::sqrt(double(c.D / c.H));
        const auto want = reference(qkv, c.B, c.S, c.len, c.D, c.H, scale);
        std::vector<float> out(size_t(c.B * c.S * c.D), -3.0f);
        Workspace ws;
        self_attention(qkv.data(), c.B, c.S, c.len.data(), c.D, c.H, float(scale), out.data(), c.D, ws, threads);
        double err = 0;
        for (size_t i = 0; i < out.size(); ++i) err = std::max(err, std::abs(out[i] - want[i]));
        EXPECT_LE(err, 2e-5) << table->name << " B=" << c.B << " S=" << c.S << " D=" << c.D << " H=" << c.H
                             << " threads=" << threads;
      }
  }
  use_kernels(available_kernels().front()->name);
}
