// Process-wide runtime setup and a report of what runs.
#pragma once

#include <string>

namespace teach {

// Tunes glibc's allocator to keep freed buffers for reuse. Returns default_threads().
int configure_runtime();

// Threads an inference call uses by default: TEACH_THREADS when it is a positive integer, else
// every hardware thread.
int default_threads();

}  // namespace teach
