// The inference kernels (teach/infer/kernels.h) against plain double-precision references, for
// every instruction set the CPU runs: GEMM with every tail (rows, columns, packed and in-place
// B), bias, residual and activations; softmax; layer norm; and the same bits on 1 or 2 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "teach/infer/kernels.h"
#include "teach/infer/linear.h"

using namespace teach::infer;

namespace {

std::vector<float> randn(size_t n, uint64_t seed, float scale = 1.0f) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> d(0.0f, scale);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

double gelu(double x) { return 0.5 * x * (1.0 + std::erf(x / std::sqrt(2.0))); }

// Restores the table in use after a test that switches it.
struct KernelScope {
  std::string before = kernels().name;
  ~KernelScope() { use_kernels(before); }
};

class KernelsTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { use_kernels(GetParam()); }
  KernelScope scope_;
};

std::vector<std::string> isa_names() {
  std::vector<std::string> n;
  for (const auto* t : available_kernels()) n.push_back(t->name);
  return n;
}

// y = x W^T + b (+ r), act, in double, W [out, in].
std::vector<double> reference(const std::vector<float>& x, const std::vector<float>& W, const std::vector<float>& b,
                              const std::vector<float>* r, int64_t M, int64_t N, int64_t K, Activation act) {
  std::vector<double> y(size_t(M * N));
  for (int64_t i = 0; i < M; ++i)
    for (int64_t n = 0; n < N; ++n) {
      double s = b.empty() ? 0.0 : b[n];
      for (int64_t k = 0; k < K; ++k) s += double(x[i * K + k]) * W[n * K + k];
      if (r) s += (*r)[i * N + n];
      if (act == Activation::gelu) s = gelu(s);
      if (act == Activation::relu) s = std::max(s, 0.0);
      y[i * N + n] = s;
    }
  return y;
}

}  // namespace

TEST_P(KernelsTest, GemmMatchesDoubleReferenceOnEveryTail) {
  int checked = 0;
  for (int64_t M : {1, 5, 12, 13, 48, 50, 97})
    for (int64_t N : {1, 7, 31, 32, 33, 64, 135})
      for (int64_t K : {1, 3, 16, 129}) {
        const uint64_t seed = uint64_t(M * 1000003 + N * 1009 + K);
        const auto x = randn(size_t(M * K), seed), W = randn(size_t(N * K), seed + 1, 0.3f),
                   b = randn(size_t(N), seed + 2);
        const auto r = randn(size_t(M * N), seed + 3);
        std::vector<float> packed(packed_floats(N, K));
        const Linear lp = pack_linear(W.data(), b.data(), N, K, packed.data());
        // The same weights as a row-major [in, out] matrix used in place.
        std::vector<float> Wt(size_t(K * N));
        for (int64_t n = 0; n < N; ++n)
          for (int64_t k = 0; k < K; ++k) Wt[k * N + n] = W[n * K + k];
        const Linear lv = view_linear(Wt.data(), b.data(), K, N);
        const double tol = 2e-6 * std::sqrt(double(K)) * 4;
        for (Activation act : {Activation::none, Activation::gelu, Activation::relu})
          for (bool res : {false, true}) {
            const auto want = reference(x, W, b, res ? &r : nullptr, M, N, K, act);
            for (const Linear* l : {&lp, &lv}) {
              std::vector<float> y(size_t(M * N), -7.0f);
              (*l)(x.data(), M, K, y.data(), N, 1, act, res ? r.data() : nullptr, N);
              double err = 0;
              for (size_t i = 0; i < y.size(); ++i)
                err = std::max(err, std::abs(y[i] - want[i]) / (1.0 + std::abs(want[i])));
              ASSERT_LE(err, tol) << GetParam() << " M=" << M << " N=" << N << " K=" << K << " act=" << int(act)
                                  << " residual=" << res << (l == &lp ? " packed" : " in place");
              ++checked;
            }
          }
      }
  EXPECT_EQ(checked, 7 * 7 * 4 * 3 * 2 * 2);
}

TEST_P(KernelsTest, GemmWritesOnlyItsOutputAndHonoursStrides) {
  // C inside a wider buffer (ldc > N) and A rows with lda > K: nothing outside is touched.
  const int64_t M = 9, N = 20, K = 11, lda = 15, ldc = 27;
  const auto A = randn(size_t(M * lda), 5), W = randn(size_t(N * K), 6);
  std::vector<float> packed(packed_floats(N, K));
  const Linear l = pack_linear(W.data(), nullptr, N, K, packed.data());
  std::vector<float> C(size_t(M * ldc), 42.0f);
  l(A.data(), M, lda, C.data(), ldc, 1);
  for (int64_t i = 0; i < M; ++i)
    for (int64_t n = 0; n < ldc; ++n) {
      if (n >= N) {
        EXPECT_EQ(C[i * ldc + n], 42.0f);
        continue;
      }
      double s = 0;
      for (int64_t k = 0; k < K; ++k) s += double(A[i * lda + k]) * W[n * K + k];
      EXPECT_NEAR(C[i * ldc + n], s, 1e-5);
    }
}

TEST_P(KernelsTest, ResultsDoNotDependOnTheThreadCount) {
  const int64_t M = 300, N = 260, K = 200;
  const auto x = randn(size_t(M * K), 11), W = randn(size_t(N * K), 12, 0.1f), b = randn(size_t(N), 13);
  std::vector<float> packed(packed_floats(N, K));
  const Linear l = pack_linear(W.data(), b.data(), N, K, packed.data());
  std::vector<float> y1(size_t(M * N)), y2(size_t(M * N));
  l(x.data(), M, K, y1.data(), N, 1, Activation::gelu);
  l(x.data(), M, K, y2.data(), N, 2, Activation::gelu);
  EXPECT_EQ(y1, y2);  // bitwise: each element is summed in one order by one thread
}

TEST_P(KernelsTest, SoftmaxMatchesDouble) {
  const KernelTable& k = kernels();
  for (int64_t n : {1, 2, 7, 16, 17, 33, 100, 1921}) {
    auto x = randn(size_t(n), uint64_t(n), 4.0f);
    if (n > 3) x[1] = -1e9f, x[2] = 80.0f;  // a masked-like score and a large one
    std::vector<double> e(static_cast<size_t>(n));
    double m = -INFINITY, s = 0;
    for (float v : x) m = std::max(m, double(v));
    for (int64_t i = 0; i < n; ++i) s += e[i] = std::exp(double(x[i]) - m);
    k.softmax(x.data(), n);
    double err = 0, total = 0;
    for (int64_t i = 0; i < n; ++i) err = std::max(err, std::abs(x[i] - e[i] / s)), total += x[i];
    EXPECT_LE(err, 2e-7) << "n=" << n;
    EXPECT_NEAR(total, 1.0, 1e-5);
    if (n > 3) {
      EXPECT_EQ(x[1], 0.0f);  // exp underflows to exactly 0
    }
  }
}

TEST_P(KernelsTest, LayerNormMatchesDouble) {
  const KernelTable& k = kernels();
  for (int64_t n : {1, 5, 16, 128, 135, 256, 300}) {
    auto x = randn(size_t(n), uint64_t(n) + 99, 3.0f);
    for (auto& v : x) v += 10.0f;  // an offset, as residual streams have
    const auto g = randn(size_t(n), 1), b = randn(size_t(n), 2);
    double mean = 0, var = 0;
    for (float v : x) mean += v;
    mean /= double(n);
    for (float v : x) var += (v - mean) * (v - mean);
    var /= double(n);
    std::vector<double> want(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) want[i] = (x[i] - mean) / std::sqrt(var + 1e-5) * g[i] + b[i];
    k.layer_norm(x.data(), n, g.data(), b.data(), 1e-5f);
    double err = 0;
    for (int64_t i = 0; i < n; ++i) err = std::max(err, std::abs(x[i] - want[i]));
    EXPECT_LE(err, 2e-5) << "n=" << n;
  }
}

TEST_P(KernelsTest, ActivationsMatchDouble) {
  const KernelTable& k = kernels();
  std::vector<float> x;
  for (int i = -1200; i <= 1200; ++i) x.push_back(float(i) / 100.0f);  // -12 .. 12, odd length
  auto g = x, r = x;
  k.activate(g.data(), int64_t(g.size()), Activation::gelu);
  k.activate(r.data(), int64_t(r.size()), Activation::relu);
  double err = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    err = std::max(err, std::abs(g[i] - gelu(x[i])));
    EXPECT_EQ(r[i], std::max(x[i], 0.0f));
  }
  EXPECT_LE(err, 2e-6);  // A&S 7.1.26 erf: |error| <= 1.5e-7, times |x| / 2 plus float rounding
}

INSTANTIATE_TEST_SUITE_P(Isa, KernelsTest, ::testing::ValuesIn(isa_names()), [](const auto& p) { return p.param; });

TEST(Kernels, EveryIsaGivesTheSameGemmToRounding) {
  KernelScope scope;
  const int64_t M = 37, N = 70, K = 90;
  const auto x = randn(size_t(M * K), 21), W = randn(size_t(N * K), 22, 0.2f), b = randn(size_t(N), 23);
  std::vector<float> packed(packed_floats(N, K));
  const Linear l = pack_linear(W.data(), b.data(), N, K, packed.data());
  std::vector<float> first;
  for (const auto* t : available_kernels()) {
    use_kernels(t->name);
    std::vector<float> y(size_t(M * N));
    l(x.data(), M, K, y.data(), N, 2, Activation::gelu);
    if (first.empty()) first = y;
    for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(y[i], first[i], 1e-5) << t->name;
  }
  EXPECT_GE(available_kernels().size(), 1u);
  EXPECT_STREQ(available_kernels().back()->name, "generic");
}

TEST(Kernels, UnknownIsaIsAOneLineError) {
  try {
    use_kernels("avx9000");
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("TEACH_ISA: 'avx9000' is not available"), std::string::npos) << e.what();
  }
}
