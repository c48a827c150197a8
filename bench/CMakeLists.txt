# Benchmark programs (bench/run.sh drives them and writes bench/RESULTS.md).
#   bench_core      the torch-free core: generation by stage, the decoder alone
#   bench_gemm      GEMM backends on the TEACH shapes (teach's kernels, OpenBLAS, BLIS, oneDNN, Eigen)
#   bench_libtorch  teach-train's LibTorch modules: forward_seq, a training step, random paper-size models
#   bench_dataset   datasets at scale (bench/train_memory.sh): a corpus repeated K times, load costs
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE teach)
teach_needs_plugins(bench_core)
add_executable(bench_dataset bench_dataset.cpp)
target_link_libraries(bench_dataset PRIVATE teach)
teach_needs_plugins(bench_dataset)

# Debian's dnnl CMake config insists on OpenCL (its GPU runtime): find the CPU library directly.
find_library(TEACH_DNNL_LIB dnnl)
find_path(TEACH_DNNL_INCLUDE oneapi/dnnl/dnnl.hpp)
find_package(Eigen3 QUIET)
if(TEACH_DNNL_LIB AND TEACH_DNNL_INCLUDE AND Eigen3_FOUND)
  add_library(bench_gemm_eigen OBJECT bench_gemm_eigen.cpp)
  target_link_libraries(bench_gemm_eigen PRIVATE Eigen3::Eigen)
  target_compile_options(bench_gemm_eigen PRIVATE -O3 -march=x86-64-v3 -fopenmp)
  add_executable(bench_gemm bench_gemm.cpp $<TARGET_OBJECTS:bench_gemm_eigen>)
  target_include_directories(bench_gemm PRIVATE ${TEACH_DNNL_INCLUDE})
  target_link_libraries(bench_gemm PRIVATE teach ${TEACH_DNNL_LIB} OpenMP::OpenMP_CXX dl)
else()
  message(STATUS "bench_gemm skipped: it needs libdnnl-dev and libeigen3-dev")
endif()

if(TEACH_TORCH)
  add_executable(bench_libtorch bench_libtorch.cpp)
  target_link_libraries(bench_libtorch PRIVATE teach_train)
  teach_reuse_pch(bench_libtorch)
endif()
