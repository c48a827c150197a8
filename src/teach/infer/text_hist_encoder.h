// The past-conditioned text encoder of TEACH (model kind "teach") or TEMOS's text encoder
// ("temos") for inference, DEFINITIONS §4:
//   TEACH: [mu, logvar, PastEncoder(past) (P tokens), SEP, text + pe]; the past frames are
//          skel_embedding + pe, encoded alone by the same transformer.
//   TEMOS: [mu, logvar, text] + pe over the whole sequence.
// text = projection(ReLU(token features)). Outputs mu = out[0], logvar = out[1].
#pragma once

#include <vector>

#include "teach/formats/model_config.h"
#include "teach/infer/positional.h"
#include "teach/infer/transformer.h"
#include "teach/infer/weights.h"

namespace teach::infer {

class TextHistEncoder {
 public:
  // Requests this module's weights ("textencoder.*") from `w`; usable once w.pack() ran.
  TextHistEncoder(const model::ModelConfig& cfg, WeightPacker& w, const PositionalTable& pe);
  TextHistEncoder(const TextHistEncoder&) = delete;

  // One sequence: token features [L, text_dim] (L >= 0) and, for TEACH, past [P, nfeats]
  // normalized features (null for the first action). mu and logvar receive latent_dim floats.
  void forward(const float* tokens, int64_t L, const float* past, float* mu, float* logvar, Workspace& ws,
               int threads) const;

 private:
  model::ModelConfig cfg_;
  const PositionalTable& pe_;
  Linear projection_, skel_embedding_;
  const float* mu_token_ = nullptr;
  const float* logvar_token_ = nullptr;
  const float* sep_token_ = nullptr;
  std::vector<EncoderLayer> layers_;
};

}  // namespace teach::infer
