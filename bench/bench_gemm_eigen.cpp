// Eigen's GEMM for bench_gemm.cpp, compiled with -march=x86-64-v3 -fopenmp (bench/CMakeLists.txt).
#include <Eigen/Core>

void eigen_gemm(const float* A, const float* W, float* C, int M, int N, int K, int threads) {
  using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::setNbThreads(threads);
  Eigen::Map<const Mat> a(A, M, K), w(W, N, K);
  Eigen::Map<Mat> c(C, M, N);
  c.noalias() = a * w.transpose();
}
