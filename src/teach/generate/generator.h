// Generating one continuous motion from a sequence of instructions (DEFINITIONS §6, forward_seq).
//
// TEACH: each action is decoded from z_i ~ q_text(text_i | last P frames of action i-1); the
// actions' features are concatenated and inverted once (velocities integrate across the whole
// sequence); then at each boundary the next action is aligned to the previous one (heading and
// position) and the W frames between them are filled by Slerp. Independent: the same with
// every action generated alone by TEMOS. Joint: one TEMOS pass over the ", "-joined texts.
// Everything runs on the torch-free inference path (teach/infer).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "teach/body/motion.h"
#include "teach/body/motion_result.h"
#include "teach/core/enums.h"
#include "teach/core/random.h"
#include "teach/features/normalization.h"
#include "teach/infer/teach_net.h"
#include "teach/teach.hpp"  // Action
#include "teach/text/text_encoder.h"

namespace teach::generate {

struct GenerateOptions {
  int64_t slerp_window = 8;  // W; 0 disables Slerp
  Align align = Align::full;
  bool mean = false;   // decode mu instead of a sample
  uint64_t seed = 0;   // the noise stream (core/random.h)
  int threads = 0;     // 0: the process default (runtime.h)
  bool ground = true;  // foot grounding after alignment and Slerp (grounding.h)
};

// The standard-normal noise of action `index` (latent_dim values); the default draws them from
// NormalStream(seed) in action order. Tests pass fixed noise to compare with LibTorch.
using NoiseFn = std::function<void(size_t index, float* eps, int64_t dim)>;

// Checks the actions for a model with P past frames: texts non-empty, every duration longer
// than W and P and at most max_frames, the whole sequence at most max_total frames (a Joint
// model's single pass is bounded by its positional encoding). One-line errors, which number the
// actions from first_number (a session's append checks its action on its own).
inline constexpr int64_t kMaxActionFrames = 4000;
void validate_actions(const std::vector<Action>& actions, const GenerateOptions& opt, int64_t hist_frames,
                      int64_t max_frames = kMaxActionFrames, int64_t max_total = 100 * kMaxActionFrames,
                      int64_t first_number = 1);

// Steps 1-2 of §6 at one boundary: the action of `length` frames after frame `end` (the last of
// the one before) is aligned to it and its first W frames filled by Slerp, in place. Only that
// action's frames change, so what came before is final.
void join_action(body::Motion& m, int64_t end, int64_t length, const GenerateOptions& opt);
// The same at every boundary of a concatenated motion: alignment and Slerp at every boundary, in place;
// lengths = frames per action (summing to the motion's frames).
void align_and_slerp(body::Motion& m, const std::vector<int64_t>& lengths, const GenerateOptions& opt);

// What a per-action decode carries from one action to the next (the past frames, the travel
// angle, the noise position): a session's state between appends.
struct DecodeState {
  explicit DecodeState(uint64_t seed) : stream(seed) {}
  std::vector<float> past;  // the last P normalized frames of the previous action (TEACH)
  double angle = 0;         // ActionFrame::travel: where the previous action ended travelling
  NormalStream stream;      // the noise, in action order
  size_t draws = 0;         // latents drawn so far (NoiseFn's index)
  int64_t actions = 0;      // actions decoded so far
};

class Generator {
 public:
  // A model file (safetensors) written by teach-train; the text encoder must be the model's.
  Generator(const std::filesystem::path& model_path, std::shared_ptr<text::TextEncoder> text);
  Generator(std::shared_ptr<const infer::TeachNet> net, std::shared_ptr<text::TextEncoder> text);

  // validate_actions with this model's past frames and, for Joint, its one-pass length limit.
  void validate(const std::vector<Action>& actions, const GenerateOptions& opt) const;
  // Thread-safe: concurrent calls each use their thread's workspace.
  body::MotionResult generate(const std::vector<Action>& actions, const GenerateOptions& opt,
                              const NoiseFn& noise = nullptr) const;
  // The normalized features (frames x nfeats) of each action before inversion.
  std::vector<std::vector<float>> decode_actions(const std::vector<Action>& actions, const GenerateOptions& opt,
                                                 const NoiseFn& noise = nullptr) const;
  // One action of a per-action method (not one_pass), after the `st.actions` before it: its
  // normalized features (frames x nfeats; a later action's first W frames are placeholders for
  // Slerp). Advances st. decode_actions is this in a loop.
  std::vector<float> decode_next(DecodeState& st, const Action& action, const GenerateOptions& opt,
                                 const NoiseFn& noise = nullptr) const;
  // Unnormalized, inverted, aligned and Slerped motion of decode_actions' output.
  body::Motion postprocess(const std::vector<std::vector<float>>& parts, const std::vector<Action>& actions,
                           const GenerateOptions& opt) const;

  Method method() const { return net_->config().method; }
  const model::ModelConfig& model_config() const { return net_->config(); }
  const formats::ModelMeta& meta() const { return net_->meta(); }
  text::TextEncoder& text_encoder() const { return *text_; }
  int64_t max_frames() const { return net_->decoder().max_frames(); }  // of one decoder pass
  const features::Normalizer& normalizer() const { return norm_; }

 private:
  // z = mu + exp(logvar / 2) eps with the next noise of st, or mu (opt.mean).
  std::vector<float> latent(const float* mu, const float* logvar, DecodeState& st, const GenerateOptions& opt,
                            const NoiseFn& noise) const;

  std::shared_ptr<const infer::TeachNet> net_;
  features::Normalizer norm_;
  std::shared_ptr<text::TextEncoder> text_;
};

// A motion into the exporters' struct, with FK.
body::MotionResult to_motion_result(const body::Motion& m, const std::vector<Action>& actions, double fps = 30);

}  // namespace teach::generate
