#include "teach/infer/motion_decoder.h"

#include <algorithm>
#include <cstring>

#include "teach/core/error.h"

namespace teach::infer {

MotionDecoder::MotionDecoder(const model::ModelConfig& c, WeightPacker& w, const PositionalTable& pe)
    : cfg_(c), pe_(pe), layers_(size_t(c.num_layers)) {
  for (int64_t l = 0; l < c.num_layers; ++l)
    w.decoder_layer("motiondecoder.seqTransDecoder.layers." + std::to_string(l) + ".", c.latent_dim, c.ff_size,
                    c.num_heads, &layers_[size_t(l)]);
  w.linear("motiondecoder.final_layer", c.nfeats, c.latent_dim, &final_layer_);
}

void MotionDecoder::first_block(int64_t T, float* x, Workspace& ws, int threads) const {
  const int64_t D = cfg_.latent_dim;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = cache_.begin(); it != cache_.end(); ++it)
      if (it->T == T) {
        std::memcpy(x, it->x.data(), size_t(T * D) * sizeof(float));
        cache_.splice(cache_.begin(), cache_, it);
        return;
      }
  }
  std::memcpy(x, pe_.rows(T), size_t(T * D) * sizeof(float));  // zeros + pe
  layers_[0].self_attn(x, 1, T, nullptr, ws, threads);
  const size_t n = size_t(T * D);
  if (n > kCacheFloats) return;
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& c : cache_)
    if (c.T == T) return;  // another thread was first
  cache_.push_front({T, std::vector<float>(x, x + n)});
  cached_floats_ += n;
  while (cached_floats_ > kCacheFloats) {
    cached_floats_ -= cache_.back().x.size();
    cache_.pop_back();
  }
}

void MotionDecoder::forward(const float* z, int64_t T, float* features, Workspace& ws, int threads) const {
  if (T < 1) throw Error("motion decoder: lengths must be positive");
  if (T > pe_.max_len())
    throw Error("positional encoding: sequence of " + std::to_string(T) + " exceeds " + std::to_string(pe_.max_len()));
  const int64_t D = cfg_.latent_dim;
  float* x = ws.get(Slot::x, size_t(T * D));
  first_block(T, x, ws, threads);
  decoder_forward(layers_, x, 1, T, nullptr, z, ws, threads, /*skip_first_self_attn=*/true);
  final_layer_(x, T, D, features, cfg_.nfeats, threads);
}

}  // namespace teach::infer
