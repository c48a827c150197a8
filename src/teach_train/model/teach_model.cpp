#include "teach_train/model/teach_model.h"

#include <torch/torch.h>

#include <cmath>

#include "teach/core/error.h"
#include "teach_train/model/transformer.h"

namespace teach::model {
namespace {

torch::nn::TransformerEncoder make_encoder(const ModelConfig& c) {
  auto layer = torch::nn::TransformerEncoderLayerOptions(c.latent_dim, c.num_heads)
                   .dim_feedforward(c.ff_size)
                   .dropout(c.dropout)
                   .activation(torch::kGELU);
  return torch::nn::TransformerEncoder(torch::nn::TransformerEncoderOptions(layer, c.num_layers));
}

// [B, D] copies of a learned token, as a [1, B, D] sequence element.
at::Tensor token_rows(const at::Tensor& token, int64_t B) { return token.expand({1, B, token.size(0)}); }

}  // namespace

at::Tensor Distribution::sigma() const { return (logvar * 0.5).exp(); }

NoiseFn default_noise(at::ScalarType dtype) {
  return [dtype](int64_t B, int64_t D) { return torch::randn({B, D}, torch::TensorOptions().dtype(dtype)); };
}

at::Tensor lengths_to_mask(const std::vector<int64_t>& lengths, int64_t max_len, c10::Device device) {
  int64_t T = max_len;
  for (auto l : lengths) T = std::max(T, l);
  const auto opts = torch::TensorOptions().dtype(torch::kInt64).device(device);
  auto len = torch::tensor(lengths, opts).unsqueeze(1);
  return torch::arange(T, opts).unsqueeze(0) < len;
}

PositionalEncodingImpl::PositionalEncodingImpl(int64_t d, double p, int64_t max_len) {
  dropout = register_module("dropout", torch::nn::Dropout(p));
  auto position = torch::arange(max_len, torch::kFloat32).unsqueeze(1);
  auto div = torch::exp(torch::arange(0, d, 2, torch::kFloat32) * (-std::log(10000.0) / double(d)));
  auto table = torch::zeros({max_len, d});
  table.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, 2)},
                   torch::sin(position * div));
  table.index_put_({torch::indexing::Slice(), torch::indexing::Slice(1, torch::indexing::None, 2)},
                   torch::cos(position * div).narrow(1, 0, d / 2));
  pe = register_buffer("pe", table.unsqueeze(1));
}

at::Tensor PositionalEncodingImpl::forward(const at::Tensor& x) {
  if (x.size(0) > pe.size(0))
    throw Error("positional encoding: sequence of " + std::to_string(x.size(0)) + " exceeds " +
                std::to_string(pe.size(0)));
  return dropout(x + pe.narrow(0, 0, x.size(0)).to(x.dtype()));
}

TextHistEncoderImpl::TextHistEncoderImpl(const ModelConfig& c) : cfg(c) {
  check_config(c);
  projection = register_module("projection",
                               torch::nn::Sequential(torch::nn::ReLU(), torch::nn::Linear(c.text_dim, c.latent_dim)));
  mu_token = register_parameter("mu_token", torch::randn({c.latent_dim}));
  logvar_token = register_parameter("logvar_token", torch::randn({c.latent_dim}));
  if (c.traits().past_conditioned) {
    seperation_token = register_parameter("seperation_token", torch::randn({c.latent_dim}));
    skel_embedding = register_module("skel_embedding", torch::nn::Linear(c.nfeats, c.latent_dim));
  }
  sequence_pos_encoding = register_module("sequence_pos_encoding", PositionalEncoding(c.latent_dim, c.dropout));
  seqTransEncoder = register_module("seqTransEncoder", make_encoder(c));
}

Distribution TextHistEncoderImpl::forward(const at::Tensor& text, const at::Tensor& mask, const at::Tensor& past) {
  if (text.dim() != 3 || text.size(2) != cfg.text_dim)
    throw Error("text encoder: token features must be [B, L, " + std::to_string(cfg.text_dim) + "], got " +
                c10::str(text.sizes()));
  const int64_t B = text.size(0);
  auto x = projection->forward(text).permute({1, 0, 2});  // [L, B, D]
  std::vector<at::Tensor> seq = {token_rows(mu_token, B), token_rows(logvar_token, B)};
  if (cfg.traits().past_conditioned) {
    x = sequence_pos_encoding(x);
    if (past.defined()) {
      if (past.dim() != 3 || past.size(0) != B || past.size(2) != cfg.nfeats)
        throw Error("text encoder: past frames must be [B, P, nfeats], got " + c10::str(past.sizes()));
      // The released code encodes the past with the text encoder's own transformer.
      auto h = sequence_pos_encoding(skel_embedding(past).permute({1, 0, 2}));
      seq.push_back(encoder_forward(*seqTransEncoder, h));
    }
    seq.push_back(token_rows(seperation_token, B));
    seq.push_back(x);
  } else {
    if (past.defined()) throw Error("text encoder: a TEMOS model takes no past frames");
    seq.push_back(x);
  }
  auto xseq = torch::cat(seq, 0);
  if (!cfg.traits().past_conditioned) xseq = sequence_pos_encoding(xseq);
  const int64_t extra = xseq.size(0) - x.size(0);
  auto aug = torch::cat({torch::ones({B, extra}, mask.options().dtype(torch::kBool)), mask.to(torch::kBool)}, 1);
  auto out = encoder_forward(*seqTransEncoder, xseq, aug.logical_not());
  return {out[0], out[1]};
}

MotionEncoderImpl::MotionEncoderImpl(const ModelConfig& c) {
  check_config(c);
  skel_embedding = register_module("skel_embedding", torch::nn::Linear(c.nfeats, c.latent_dim));
  mu_token = register_parameter("mu_token", torch::randn({c.latent_dim}));
  logvar_token = register_parameter("logvar_token", torch::randn({c.latent_dim}));
  sequence_pos_encoding = register_module("sequence_pos_encoding", PositionalEncoding(c.latent_dim, c.dropout));
  seqTransEncoder = register_module("seqTransEncoder", make_encoder(c));
}

Distribution MotionEncoderImpl::forward(const at::Tensor& features, const std::vector<int64_t>& lengths) {
  const int64_t B = features.size(0);
  if (int64_t(lengths.size()) != B) throw Error("motion encoder: one length per sequence expected");
  auto x = skel_embedding(features).permute({1, 0, 2});
  auto xseq = sequence_pos_encoding(torch::cat({token_rows(mu_token, B), token_rows(logvar_token, B), x}, 0));
  auto mask = lengths_to_mask(lengths, features.size(1), features.device());
  auto aug = torch::cat({torch::ones({B, 2}, mask.options()), mask}, 1);
  auto out = encoder_forward(*seqTransEncoder, xseq, aug.logical_not());
  return {out[0], out[1]};
}

MotionDecoderImpl::MotionDecoderImpl(const ModelConfig& c) : cfg(c) {
  check_config(c);
  sequence_pos_encoding = register_module("sequence_pos_encoding", PositionalEncoding(c.latent_dim, c.dropout));
  auto layer = torch::nn::TransformerDecoderLayerOptions(c.latent_dim, c.num_heads)
                   .dim_feedforward(c.ff_size)
                   .dropout(c.dropout)
                   .activation(torch::kGELU);
  seqTransDecoder = register_module(
      "seqTransDecoder", torch::nn::TransformerDecoder(torch::nn::TransformerDecoderOptions(layer, c.num_layers)));
  final_layer = register_module("final_layer", torch::nn::Linear(c.latent_dim, c.nfeats));
}

at::Tensor MotionDecoderImpl::forward(const at::Tensor& z, const std::vector<int64_t>& lengths) {
  const int64_t B = z.size(0);
  if (int64_t(lengths.size()) != B) throw Error("motion decoder: one length per latent expected");
  for (auto l : lengths)
    if (l < 1) throw Error("motion decoder: lengths must be positive");
  auto mask = lengths_to_mask(lengths, -1, z.device());  // [B, T]
  const int64_t T = mask.size(1);
  auto queries = sequence_pos_encoding(torch::zeros({T, B, cfg.latent_dim}, z.options()));
  auto out = decoder_forward(*seqTransDecoder, queries, z.unsqueeze(0), mask.logical_not());
  out = final_layer(out).permute({1, 0, 2});  // [B, T, nfeats]
  return out * mask.unsqueeze(-1).to(out.dtype());
}

TeachModelImpl::TeachModelImpl(const ModelConfig& c) : cfg(c) {
  check_config(c);
  textencoder = register_module("textencoder", TextHistEncoder(c));
  if (c.motion_branch) motionencoder = register_module("motionencoder", MotionEncoder(c));
  motiondecoder = register_module("motiondecoder", MotionDecoder(c));
}

}  // namespace teach::model
