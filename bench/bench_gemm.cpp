// GEMM backends for the inference path, measured on the shapes of the TEACH layers: teach's own
// micro-kernels (each instruction set), OpenBLAS (Debian's openmp build, with the environment's
// OPENBLAS_CORETYPE as it is), BLIS, oneDNN (matmul primitive and dnnl_sgemm) and Eigen
// (compiled for x86-64-v3, the widest target a shipped binary could assume). C = A W^T with
// A [M, K] and W [N, K] (PyTorch's Linear layout), float32, on 1 and 2 threads.
//
//   bench_gemm [--runs N]      prints one JSON object: {"rows": [{backend, threads, m, k, n, gflops}, ...]}
#include <dlfcn.h>
#include <omp.h>

#include <oneapi/dnnl/dnnl.h>
#include <oneapi/dnnl/dnnl.hpp>

#include <cstdio>
#include <functional>
#include <random>

#include "bench_util.h"
#include "teach/infer/kernels.h"
#include "teach/infer/linear.h"

// bench_gemm_eigen.cpp (its own flags).
void eigen_gemm(const float* A, const float* W, float* C, int M, int N, int K, int threads);

namespace {

using namespace teach;
using namespace teach::bench;

using CblasSgemm = void (*)(int, int, int, int, int, int, float, const float*, int, const float*, int, float, float*,
                            int);
constexpr int kRowMajor = 101, kNoTrans = 111, kTrans = 112;

struct Cblas {
  std::string name;
  CblasSgemm sgemm = nullptr;
  std::function<void(int)> set_threads;
};

Cblas open_cblas(const char* name, const char* lib, const char* threads_fn, const char* threads_fn2 = nullptr) {
  Cblas c;
  c.name = name;
  void* h = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
  if (!h) return c;
  c.sgemm = reinterpret_cast<CblasSgemm>(dlsym(h, "cblas_sgemm"));
  using SetFn = void (*)(int);
  auto set = reinterpret_cast<SetFn>(dlsym(h, threads_fn));
  if (!set && threads_fn2) set = reinterpret_cast<SetFn>(dlsym(h, threads_fn2));
  c.set_threads = [set](int n) {
    if (set) set(n);
    omp_set_num_threads(n);
  };
  return c;
}

// Median seconds of fn over `runs` batches of enough calls for ~20 ms each.
double time_it(const std::function<void()>& fn, double flops, int runs) {
  fn();
  const int reps = std::max(1, int(4e9 / flops / 50));
  std::vector<double> t;
  for (int r = 0; r < runs; ++r) {
    auto t0 = Clock::now();
    for (int i = 0; i < reps; ++i) fn();
    t.push_back(seconds_since(t0) / reps);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const auto a = parse_args(argc, argv, 1);
  const int runs = std::stoi(get(a, "runs", "7"));
  const std::vector<std::array<int, 3>> shapes = {
      {60, 256, 768},   {60, 256, 256},   {60, 256, 1024},  {60, 1024, 256},   {480, 256, 768},   {480, 256, 256},
      {480, 256, 1024}, {480, 1024, 256}, {1920, 256, 768}, {1920, 256, 256},  {1920, 256, 1024}, {1920, 1024, 256},
      {60, 128, 384},   {60, 128, 256},   {60, 256, 128},   {1024, 1024, 1024}};
  std::vector<Cblas> blas = {
      open_cblas("openblas", "/usr/lib/x86_64-linux-gnu/openblas-openmp/libopenblas.so.0", "openblas_set_num_threads"),
      open_cblas("blis", "/usr/lib/x86_64-linux-gnu/libblis.so.4", "bli_thread_set_num_threads")};
  nlohmann::json rows = nlohmann::json::array();
  std::mt19937 rng(1);
  std::normal_distribution<float> nd;
  dnnl::engine eng(dnnl::engine::kind::cpu, 0);
  dnnl::stream strm(eng);
  for (const auto& s : shapes) {
    const int M = s[0], K = s[1], N = s[2];
    std::vector<float> A(size_t(M) * K), W(size_t(N) * K), C(size_t(M) * N);
    for (auto& x : A) x = nd(rng);
    for (auto& x : W) x = nd(rng);
    const double flops = 2.0 * M * N * K;
    std::vector<float> packed(infer::packed_floats(N, K));
    const auto lin = infer::pack_linear(W.data(), nullptr, N, K, packed.data());
    for (int threads : {1, 2}) {
      auto add = [&](const std::string& backend, double seconds, const nlohmann::json& extra = {}) {
        nlohmann::json r = {{"backend", backend},
                            {"threads", threads},
                            {"m", M},
                            {"k", K},
                            {"n", N},
                            {"gflops", flops / seconds / 1e9}};
        if (!extra.is_null()) r.update(extra);
        rows.push_back(r);
        std::fprintf(stderr, "%-16s %d thr  %4d x %4d x %4d  %6.1f GFLOP/s\n", backend.c_str(), threads, M, K, N,
                     flops / seconds / 1e9);
      };
      for (const auto* t : infer::available_kernels()) {
        infer::use_kernels(t->name);
        add(std::string("teach-") + t->name, time_it([&] { lin(A.data(), M, K, C.data(), N, threads); }, flops, runs));
      }
      infer::use_kernels(infer::available_kernels().front()->name);
      for (auto& b : blas) {
        if (!b.sgemm) continue;
        b.set_threads(threads);
        add(b.name,
            time_it(
                [&] { b.sgemm(kRowMajor, kNoTrans, kTrans, M, N, K, 1.f, A.data(), K, W.data(), K, 0.f, C.data(), N); },
                flops, runs));
      }
      omp_set_num_threads(threads);
      {  // oneDNN matmul: W as B in its [K, N] "ba" view; the primitive made once (creation reported)
        using tag = dnnl::memory::format_tag;
        using dt = dnnl::memory::data_type;
        dnnl::memory::desc a_md({M, K}, dt::f32, tag::ab), b_md({K, N}, dt::f32, tag::ba),
            c_md({M, N}, dt::f32, tag::ab);
        auto t0 = Clock::now();
        dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a_md, b_md, c_md), eng);
        dnnl::matmul prim(pd);
        const double create = seconds_since(t0);
        dnnl::memory am(a_md, eng, A.data()), bm(b_md, eng, W.data()), cm(c_md, eng, C.data());
        add("onednn-matmul",
            time_it(
                [&] {
                  prim.execute(strm, {{DNNL_ARG_SRC, am}, {DNNL_ARG_WEIGHTS, bm}, {DNNL_ARG_DST, cm}});
                  strm.wait();
                },
                flops, runs),
            {{"impl", pd.impl_info_str()}, {"create_ms", create * 1e3}});
      }
      add("onednn-sgemm",
          time_it([&] { dnnl_sgemm('N', 'T', M, N, K, 1.f, A.data(), K, W.data(), K, 0.f, C.data(), N); }, flops,
                  runs));
      add("eigen-x86-64-v3", time_it([&] { eigen_gemm(A.data(), W.data(), C.data(), M, N, K, threads); }, flops, runs));
    }
  }
  std::printf("%s\n", nlohmann::json({{"mode", "gemm"}, {"rows", rows}}).dump().c_str());
  return 0;
}
