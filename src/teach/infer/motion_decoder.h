// TEACH's MotionDecoder for inference, DEFINITIONS §4: queries are the positional encoding of frames
// 0..T-1, the memory is the single latent z, a transformer decoder without causal mask, then
// final_layer to the features. Non-autoregressive within an action.
//
// The queries do not depend on z, so layer 0's self-attention block is a function of T alone:
// its output is computed once per length and kept (exact: the same computation, reused).
#pragma once

#include <list>
#include <memory>
#include <mutex>
#include <vector>

#include "teach/formats/model_config.h"
#include "teach/infer/positional.h"
#include "teach/infer/transformer.h"
#include "teach/infer/weights.h"

namespace teach::infer {

class MotionDecoder {
 public:
  MotionDecoder(const model::ModelConfig& cfg, WeightPacker& w, const PositionalTable& pe);
  MotionDecoder(const MotionDecoder&) = delete;

  // features [T, nfeats] from a latent z [latent_dim].
  void forward(const float* z, int64_t T, float* features, Workspace& ws, int threads) const;
  int64_t max_frames() const { return pe_.max_len(); }

 private:
  // Layer 0's self-attention output for T frames: from the cache or computed into `x`.
  void first_block(int64_t T, float* x, Workspace& ws, int threads) const;

  model::ModelConfig cfg_;
  const PositionalTable& pe_;
  std::vector<DecoderLayer> layers_;
  Linear final_layer_;

  struct Cached {
    int64_t T;
    std::vector<float> x;
  };
  static constexpr size_t kCacheFloats = size_t(8) << 20;  // 32 MiB of cached lengths at most
  mutable std::mutex mu_;
  mutable std::list<Cached> cache_;  // most recently used first
  mutable size_t cached_floats_ = 0;
};

}  // namespace teach::infer
