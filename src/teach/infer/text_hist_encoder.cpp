#include "teach/infer/text_hist_encoder.h"

#include <algorithm>
#include <cstring>

#include "teach/core/error.h"

namespace teach::infer {

TextHistEncoder::TextHistEncoder(const model::ModelConfig& c, WeightPacker& w, const PositionalTable& pe)
    : cfg_(c), pe_(pe), layers_(size_t(c.num_layers)) {
  const int64_t D = c.latent_dim;
  w.linear("textencoder.projection.1", D, c.text_dim, &projection_);
  mu_token_ = w.f32("textencoder.mu_token", {D});
  logvar_token_ = w.f32("textencoder.logvar_token", {D});
  if (c.traits().past_conditioned) {
    sep_token_ = w.f32("textencoder.seperation_token", {D});
    w.linear("textencoder.skel_embedding", D, c.nfeats, &skel_embedding_);
  }
  for (int64_t l = 0; l < c.num_layers; ++l)
    w.encoder_layer("textencoder.seqTransEncoder.layers." + std::to_string(l) + ".", D, c.ff_size, c.num_heads,
                    &layers_[size_t(l)]);
}

void TextHistEncoder::forward(const float* tokens, int64_t L, const float* past, float* mu, float* logvar,
                              Workspace& ws, int threads) const {
  const int64_t D = cfg_.latent_dim, P = cfg_.hist_frames;
  if (L < 0) throw Error("text encoder: negative token count");
  const bool teach = cfg_.traits().past_conditioned;
  if (past && !teach) throw Error("text encoder: a TEMOS model takes no past frames");
  const int64_t prefix = teach ? (past ? 2 + P + 1 : 3) : 2, S = prefix + L;
  float* x = ws.get(Slot::x, size_t(S * D));
  // projection(ReLU(tokens)) into the text rows.
  // An empty text has no token rows (torch's all-padding row is masked out: the same result).
  float* relu = ws.get(Slot::text, size_t(std::max<int64_t>(L, 1) * cfg_.text_dim));
  for (int64_t i = 0; i < L * cfg_.text_dim; ++i) relu[i] = std::max(tokens[i], 0.0f);
  float* text = x + prefix * D;
  if (L > 0) projection_(relu, L, cfg_.text_dim, text, D, threads);
  std::memcpy(x, mu_token_, size_t(D) * sizeof(float));
  std::memcpy(x + D, logvar_token_, size_t(D) * sizeof(float));
  if (teach) {
    const float* pe = pe_.rows(std::max<int64_t>({L, P, 1}));
    for (int64_t i = 0; i < L * D; ++i) text[i] += pe[i];
    if (past) {
      // PastEncoder: the text encoder's own transformer over the P embedded frames alone.
      float* h = ws.get(Slot::past, size_t(P * D));
      skel_embedding_(past, P, cfg_.nfeats, h, D, threads);
      for (int64_t i = 0; i < P * D; ++i) h[i] += pe[i];
      encoder_forward(layers_, h, 1, P, nullptr, ws, threads);
      std::memcpy(x + 2 * D, h, size_t(P * D) * sizeof(float));
    }
    std::memcpy(x + (prefix - 1) * D, sep_token_, size_t(D) * sizeof(float));
  } else {
    const float* pe = pe_.rows(S);
    for (int64_t i = 0; i < S * D; ++i) x[i] += pe[i];
  }
  encoder_forward(layers_, x, 1, S, nullptr, ws, threads);
  std::memcpy(mu, x, size_t(D) * sizeof(float));
  std::memcpy(logvar, x + D, size_t(D) * sizeof(float));
}

}  // namespace teach::infer
