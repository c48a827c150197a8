#include "teach/infer/buffer.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace teach::infer {
namespace {

constexpr size_t kHuge = size_t(2) << 20;
constexpr size_t kMapFrom = size_t(1) << 20;

}  // namespace

void FloatBuffer::Free::operator()(float* p) const {
  if (!p) return;
  if (bytes >= kMapFrom)
    munmap(p, bytes);
  else
    std::free(p);
}

FloatBuffer::FloatBuffer(size_t n) { reserve(n); }

float* FloatBuffer::reserve(size_t n) {
  if (n <= size_ && data_) return data_.get();
  const size_t bytes = std::max<size_t>(n, 1) * sizeof(float);
  float* p = nullptr;
  size_t held = bytes;
  if (bytes >= kMapFrom) {
    held = (bytes + kHuge - 1) / kHuge * kHuge;
    // Over-map by one huge page and trim, so the buffer starts on a 2 MiB boundary.
    void* m = mmap(nullptr, held + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) throw std::bad_alloc();
    const auto base = reinterpret_cast<uintptr_t>(m), start = (base + kHuge - 1) / kHuge * kHuge;
    if (start > base) munmap(m, start - base);
    if (const size_t tail = base + held + kHuge - (start + held)) munmap(reinterpret_cast<void*>(start + held), tail);
#ifdef MADV_HUGEPAGE
    madvise(reinterpret_cast<void*>(start), held, MADV_HUGEPAGE);
#endif
    p = reinterpret_cast<float*>(start);  // anonymous mappings are zero-filled
  } else {
    held = (bytes + 63) / 64 * 64;
    p = static_cast<float*>(std::aligned_alloc(64, held));
    if (!p) throw std::bad_alloc();
    std::fill(p, p + held / sizeof(float), 0.0f);
  }
  data_ = std::unique_ptr<float, Free>(p, Free{held});
  size_ = held / sizeof(float);
  return p;
}

}  // namespace teach::infer
