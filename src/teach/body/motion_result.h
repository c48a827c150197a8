// A generated (or loaded) motion on the 22-joint SMPL body, as every exporter takes it. Plain
// C++ (no torch) so exporters and viewers build without it.
//
// World: teach's Z-up AMASS world, metres, `fps` frames per second. Exporters that need Y up
// (BVH, glTF, three.js) convert with body::kZupToYup.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace teach::body {

struct MotionResult {
  double fps = 30;
  int64_t frames = 0;
  // Per frame: global root orientation then 21 local rotations, row-major 3x3 each:
  // rots[((t * 22 + j) * 9) + r * 3 + c].
  std::vector<double> rots;
  std::vector<double> transl;  // frames x 3
  std::vector<double> joints;  // frames x 22 x 3, world positions (FK of rots + transl)
  std::vector<std::string> texts;
  std::vector<int64_t> lengths;  // frames of each action; they sum to `frames`

  // Index of the action a frame belongs to.
  int action_at(int64_t frame) const {
    int64_t end = 0;
    for (size_t i = 0; i < lengths.size(); ++i) {
      end += lengths[i];
      if (frame < end) return int(i);
    }
    return lengths.empty() ? -1 : int(lengths.size()) - 1;
  }
  std::array<double, 3> joint(int64_t t, int j) const {
    const double* p = &joints[size_t((t * 22 + j) * 3)];
    return {p[0], p[1], p[2]};
  }
};

// Checks sizes and finiteness; throws teach::Error naming the problem.
void validate(const MotionResult& m);

}  // namespace teach::body
