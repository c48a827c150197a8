// TEACH (past-conditioned) and TEMOS (the Independent / Joint baselines) as LibTorch modules,
// DEFINITIONS §4. Parameter names follow the authors' released modules one to one (see
// docs/MODEL_PARAMETERS.md), so a converted official checkpoint maps by name:
//   textencoder.{projection.1, mu_token, logvar_token, seperation_token, skel_embedding,
//                seqTransEncoder.layers.N.*}
//   motionencoder.{skel_embedding, mu_token, logvar_token, seqTransEncoder.layers.N.*}
//   motiondecoder.{seqTransDecoder.layers.N.*, final_layer}
// Transformers are sequence-first ([S, B, D]) post-norm layers with GELU, as torch.nn's.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/dropout.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/transformer.h>

#include <nlohmann/json.hpp>

#include "teach/formats/model_config.h"

#include <functional>
#include <string>
#include <vector>

namespace teach::model {

// A diagonal Gaussian: mu and logvar, [B, D]; sigma = exp(logvar / 2).
struct Distribution {
  at::Tensor mu, logvar;
  at::Tensor sigma() const;
  at::Tensor sample(const at::Tensor& eps) const { return mu + sigma() * eps; }
};

// Draws the standard-normal noise of a reparameterized sample, shape [B, D]. Training uses the
// global generator; tests pass fixed tensors in the order the model asks.
using NoiseFn = std::function<at::Tensor(int64_t B, int64_t D)>;
NoiseFn default_noise(at::ScalarType dtype = at::kFloat);

// Sinusoidal positional encoding (max_len 5000) followed by dropout; x is [S, B, D].
class PositionalEncodingImpl : public torch::nn::Module {
 public:
  PositionalEncodingImpl(int64_t d_model, double dropout, int64_t max_len = 5000);
  at::Tensor forward(const at::Tensor& x);
  torch::nn::Dropout dropout{nullptr};
  at::Tensor pe;  // [max_len, 1, D] buffer
};
TORCH_MODULE(PositionalEncoding);

// The past-conditioned text encoder of TEACH (kind "teach") or TEMOS's text encoder.
// TEACH: [mu, logvar, past (P encoded tokens), SEP, text] with positional encoding on the text
// tokens and on the past frames (each from 0); the past frames go through the SAME transformer
// alone first. TEMOS: [mu, logvar, text] with positional encoding over the whole sequence.
class TextHistEncoderImpl : public torch::nn::Module {
 public:
  explicit TextHistEncoderImpl(const ModelConfig& cfg);
  // text [B, L, text_dim], mask [B, L] (true = token); past [B, P, nfeats] or undefined.
  Distribution forward(const at::Tensor& text, const at::Tensor& mask, const at::Tensor& past = {});

  ModelConfig cfg;
  torch::nn::Sequential projection{nullptr};
  at::Tensor mu_token, logvar_token, seperation_token;
  torch::nn::Linear skel_embedding{nullptr};
  PositionalEncoding sequence_pos_encoding{nullptr};
  torch::nn::TransformerEncoder seqTransEncoder{nullptr};
};
TORCH_MODULE(TextHistEncoder);

// Motion encoder (training only): [mu, logvar, frames], positional encoding over all.
class MotionEncoderImpl : public torch::nn::Module {
 public:
  explicit MotionEncoderImpl(const ModelConfig& cfg);
  // features [B, T, nfeats] padded; lengths per sequence.
  Distribution forward(const at::Tensor& features, const std::vector<int64_t>& lengths);

  torch::nn::Linear skel_embedding{nullptr};
  at::Tensor mu_token, logvar_token;
  PositionalEncoding sequence_pos_encoding{nullptr};
  torch::nn::TransformerEncoder seqTransEncoder{nullptr};
};
TORCH_MODULE(MotionEncoder);

// Non-autoregressive motion decoder: queries = zeros + positional encoding (0..F-1), memory =
// the latent z alone, padding mask, no causal mask; padded frames are zero.
class MotionDecoderImpl : public torch::nn::Module {
 public:
  explicit MotionDecoderImpl(const ModelConfig& cfg);
  at::Tensor forward(const at::Tensor& z, const std::vector<int64_t>& lengths);  // [B, T, nfeats]

  ModelConfig cfg;
  PositionalEncoding sequence_pos_encoding{nullptr};
  torch::nn::TransformerDecoder seqTransDecoder{nullptr};
  torch::nn::Linear final_layer{nullptr};
};
TORCH_MODULE(MotionDecoder);

class TeachModelImpl : public torch::nn::Module {
 public:
  explicit TeachModelImpl(const ModelConfig& cfg);
  ModelConfig cfg;
  TextHistEncoder textencoder{nullptr};
  MotionEncoder motionencoder{nullptr};  // null without motion_branch
  MotionDecoder motiondecoder{nullptr};
};
TORCH_MODULE(TeachModel);

// [B, T] bool, true inside each length.
at::Tensor lengths_to_mask(const std::vector<int64_t>& lengths, int64_t max_len = -1, c10::Device device = c10::kCPU);

}  // namespace teach::model
