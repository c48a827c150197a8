#include "teach/runtime/runtime.h"

#include <malloc.h>

#include <cstdlib>
#include <sstream>
#include <thread>

namespace teach {

int configure_runtime() {
  // glibc hands blocks above its mmap threshold (128 KiB, raised only as such blocks are freed)
  // back to the kernel and trims the heap top beyond 128 KiB, so the same multi-MiB buffers
  // would be faulted in page by page again in every call. Keep blocks up to 32 MiB (glibc's
  // ceiling) in the heap and let it keep its top; the cost is that RSS stays at its peak.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  return default_threads();
}

int default_threads() {
  int n = static_cast<int>(std::thread::hardware_concurrency());
  if (const char* env = std::getenv("TEACH_THREADS")) {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end != env && *end == '\0' && v > 0 && v <= 1024) n = static_cast<int>(v);
  }
  return n < 1 ? 1 : n;
}

}  // namespace teach
