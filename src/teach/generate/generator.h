// Generating one continuous motion from a sequence of instructions (SPEC §6, forward_seq).
//
// TEACH: each action is decoded from z_i ~ q_text(text_i | last P frames of action i-1); the
// actions' features are concatenated and inverted once (velocities integrate across the whole
// sequence); then at each boundary the next action is aligned to the previous one (heading and
// position) and the W frames between them are filled by Slerp. Independent: the same with
// every action generated alone by TEMOS. Joint: one TEMOS pass over the ", "-joined texts.
#pragma once

#include <ATen/core/Tensor.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "teach/features/normalization.h"
#include "teach/formats/prompts.h"  // Action
#include "teach/features/rfeats.h"
#include "teach/io/motion_result.h"
#include "teach/model/teach_model.h"
#include "teach/text/text_encoder.h"

namespace teach::generate {

enum class Align { full, translation, none };
enum class Method { teach, independent, joint };

struct GenerateOptions {
  int64_t slerp_window = 8;  // W; 0 disables Slerp
  Align align = Align::full;
  bool mean = false;         // decode mu instead of a sample
  uint64_t seed = 0;         // sample k of a run uses seed + k
};

// Checks the actions for a model with P past frames: texts non-empty, every duration longer
// than W and P and at most max_frames, the whole sequence at most max_total frames (a Joint
// model's single pass is bounded by its positional encoding). One-line errors.
inline constexpr int64_t kMaxActionFrames = 4000;
void validate_actions(const std::vector<Action>& actions, const GenerateOptions& opt, int64_t hist_frames,
                      int64_t max_frames = kMaxActionFrames, int64_t max_total = 100 * kMaxActionFrames);

// Step 2-3 of §6 on a concatenated motion: alignment and Slerp at every boundary, in place.
// rots (T, 22, 3, 3), transl (T, 3), float64; lengths = frames per action (summing to T).
void align_and_slerp(at::Tensor& rots, at::Tensor& transl, const std::vector<int64_t>& lengths, const GenerateOptions& opt);

class Generator {
 public:
  // A model file written by `teach train` (it carries its method and feature statistics).
  Generator(const std::filesystem::path& model_path, std::shared_ptr<text::TextEncoder> text);
  Generator(model::TeachModel model, Method method, features::Normalizer norm, std::shared_ptr<text::TextEncoder> text);

  // validate_actions with this model's past frames and, for Joint, its one-pass length limit.
  void validate(const std::vector<Action>& actions, const GenerateOptions& opt) const;
  io::MotionResult generate(const std::vector<Action>& actions, const GenerateOptions& opt);
  // The normalized features of each action before inversion (for tests and benchmarks).
  std::vector<at::Tensor> decode_actions(const std::vector<Action>& actions, const GenerateOptions& opt);

  Method method() const { return method_; }
  const model::ModelConfig& model_config() const { return model_->cfg; }

 private:
  model::TeachModel model_{nullptr};
  Method method_ = Method::teach;
  features::Normalizer norm_;
  std::shared_ptr<text::TextEncoder> text_;
};

// Tensors of a motion (float64 rots (T,22,3,3), transl (T,3)) into the exporters' struct, with FK.
io::MotionResult to_motion_result(const at::Tensor& rots, const at::Tensor& transl, const std::vector<Action>& actions,
                                  double fps = 30);

}  // namespace teach::generate
