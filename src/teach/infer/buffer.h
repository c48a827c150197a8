// Float storage for weights and workspaces. Fresh anonymous memory costs a page fault per
// 4 KiB on first touch (11-14 us each on the machines measured), so buffers of 1 MiB and more
// are 2 MiB-aligned and asked to be backed by transparent huge pages (one fault per 2 MiB).
#pragma once

#include <cstddef>
#include <memory>

namespace teach::infer {

class FloatBuffer {
 public:
  FloatBuffer() = default;
  explicit FloatBuffer(size_t n);  // zero-filled
  float* data() { return data_.get(); }
  const float* data() const { return data_.get(); }
  size_t size() const { return size_; }
  // Grows (never shrinks) to at least n floats; the contents are not kept.
  float* reserve(size_t n);

 private:
  struct Free {
    size_t bytes;
    void operator()(float* p) const;
  };
  std::unique_ptr<float, Free> data_{nullptr, Free{0}};
  size_t size_ = 0;
};

}  // namespace teach::infer
