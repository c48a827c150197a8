// Scratch memory of one inference call: named slots that grow to the largest size asked and
// are reused by later calls on the same workspace, so a warm call allocates nothing. One
// workspace per concurrent call (a thread's calls may share one).
#pragma once

#include <array>
#include <cstddef>

#include "teach/infer/buffer.h"

namespace teach::infer {

enum class Slot : int { x, qkv, attn, hidden, scores, kpanels, aux, text, past, feats, count };

class Workspace {
 public:
  float* get(Slot s, size_t n) { return slots_[size_t(s)].reserve(n); }

 private:
  std::array<FloatBuffer, size_t(Slot::count)> slots_;
};

}  // namespace teach::infer
