#include "teach/body/motion_result.h"

#include <cmath>

#include "teach/core/error.h"

namespace teach::body {

void validate(const MotionResult& m) {
  if (m.frames < 1) throw Error("motion: no frames");
  if (!(m.fps > 0 && std::isfinite(m.fps))) throw Error("motion: fps must be positive");
  const auto F = size_t(m.frames);
  if (m.rots.size() != F * 22 * 9 || m.transl.size() != F * 3 || m.joints.size() != F * 22 * 3)
    throw Error("motion: rots, transl and joints do not match " + std::to_string(m.frames) + " frames");
  if (m.texts.size() != m.lengths.size()) throw Error("motion: one length per text expected");
  int64_t sum = 0;
  for (auto l : m.lengths) sum += l;
  if (!m.lengths.empty() && sum != m.frames)
    throw Error("motion: action lengths sum to " + std::to_string(sum) + ", not " + std::to_string(m.frames));
  for (const auto* v : {&m.rots, &m.transl, &m.joints})
    for (double x : *v)
      if (!std::isfinite(x)) throw Error("motion: non-finite values");
}

}  // namespace teach::body
