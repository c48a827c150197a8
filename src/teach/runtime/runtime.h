// Process-wide runtime setup: torch threads from the hardware, allocator, and a report of what runs.
#pragma once

#include <string>

namespace teach {

// Sets torch's intra-op threads to the hardware count (torch defaults to 1 on these VMs),
// or to TEACH_THREADS when that is set to a positive integer, and tunes glibc's allocator to
// keep freed tensor buffers for reuse. Returns the thread count in use.
int configure_runtime();

// "OpenBLAS 0.3.21 ... (openmp)" when OpenBLAS is loaded, else a warning naming the BLAS.
std::string blas_description();

// One line per item: teach version, torch version, BLAS, threads.
std::string runtime_report();

}  // namespace teach
