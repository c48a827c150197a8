#include "teach/runtime/runtime.h"

#include <dlfcn.h>
#include <malloc.h>
#include <torch/torch.h>
#include <torch/version.h>

#include <cstdlib>
#include <sstream>
#include <thread>

namespace teach {

int configure_runtime() {
  // glibc hands blocks above its mmap threshold (128 KiB, raised only as such blocks are freed)
  // back to the kernel and trims the heap top beyond 128 KiB, so the same multi-MiB attention
  // and activation buffers were faulted in page by page again in every layer of every decode:
  // 4 to 6x of the Joint decode at 480 to 960 frames. Keep blocks up to 32 MiB (glibc's
  // ceiling) in the heap and let it keep its top; the cost is that RSS stays at its peak.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  int n = static_cast<int>(std::thread::hardware_concurrency());
  if (const char* env = std::getenv("TEACH_THREADS")) {
    char* end = nullptr;
    long v = std::strtol(env, &end, 10);
    if (end != env && *end == '\0' && v > 0 && v <= 1024) n = static_cast<int>(v);
  }
  if (n < 1) n = 1;
  at::set_num_threads(n);
  return at::get_num_threads();
}

std::string blas_description() {
  // Debian's torch calls whatever libblas.so.3 the alternatives system selects; OpenBLAS
  // identifies itself through openblas_get_config, the reference BLAS exports no such symbol.
  using ConfigFn = char* (*)();
  using ParallelFn = int (*)();
  auto config = reinterpret_cast<ConfigFn>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  if (!config) return "reference BLAS (install libopenblas0-openmp: ~20x faster)";
  std::string s = config();
  if (auto par = reinterpret_cast<ParallelFn>(dlsym(RTLD_DEFAULT, "openblas_get_parallel"))) {
    const int p = par();
    s += p == 2 ? " (openmp)" : p == 1 ? " (pthreads)" : " (serial)";
  }
  return s;
}

std::string runtime_report() {
  std::ostringstream o;
  o << "teach " << TEACH_VERSION << "\n"
    << "torch " << TORCH_VERSION << "\n"
    << "BLAS: " << blas_description() << "\n"
    << "threads: " << at::get_num_threads() << " (hardware " << std::thread::hardware_concurrency() << ")\n";
  return o.str();
}

}  // namespace teach
