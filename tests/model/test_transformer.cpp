// The lean transformer passes (model/transformer.h) against LibTorch's own
// TransformerEncoder/Decoder forward on the same modules: padding, query blocks, one- and
// several-element memories, and gradients in training mode.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "teach_train/model/transformer.h"
#include "tensor_util.h"

namespace {

using teach::test::max_abs_diff;

torch::nn::TransformerEncoder encoder(double dropout) {
  auto layer =
      torch::nn::TransformerEncoderLayerOptions(16, 4).dim_feedforward(32).dropout(dropout).activation(torch::kGELU);
  torch::nn::TransformerEncoder e(torch::nn::TransformerEncoderOptions(layer, 2));
  e->to(torch::kFloat64);
  return e;
}

torch::nn::TransformerDecoder decoder(double dropout) {
  auto layer =
      torch::nn::TransformerDecoderLayerOptions(16, 4).dim_feedforward(32).dropout(dropout).activation(torch::kGELU);
  torch::nn::TransformerDecoder d(torch::nn::TransformerDecoderOptions(layer, 2));
  d->to(torch::kFloat64);
  return d;
}

// [B, S] true = padding beyond each length.
at::Tensor padding(const std::vector<int64_t>& lengths, int64_t S) {
  auto len = torch::tensor(lengths, torch::kInt64).unsqueeze(1);
  return torch::arange(S, torch::kInt64).unsqueeze(0) >= len;
}

TEST(Transformer, EncoderMatchesLibTorchWithPadding) {
  torch::manual_seed(1);
  auto e = encoder(0.1);
  e->eval();
  torch::NoGradGuard ng;
  auto x = torch::randn({9, 3, 16}, torch::kFloat64);
  auto pad = padding({9, 4, 1}, 9);
  EXPECT_LT(max_abs_diff(teach::model::encoder_forward(*e, x, pad), e->forward(x, {}, pad)), 1e-12);
  EXPECT_LT(max_abs_diff(teach::model::encoder_forward(*e, x), e->forward(x)), 1e-12);
  // A mask with nothing padded is the same as no mask.
  EXPECT_LT(max_abs_diff(teach::model::encoder_forward(*e, x, padding({9, 9, 9}, 9)), e->forward(x)), 1e-12);
}

TEST(Transformer, DecoderMatchesLibTorchAcrossQueryBlocks) {
  torch::manual_seed(2);
  auto d = decoder(0.1);
  d->eval();
  torch::NoGradGuard ng;
  // B * H * T = 2 * 4 * 700 scores per query row: 2^20 floats hold 187 rows, so 4 blocks.
  const int64_t T = 700;
  auto tgt = torch::randn({T, 2, 16}, torch::kFloat64);
  auto pad = padding({T, 333}, T);
  for (int64_t M : {1, 3}) {
    auto mem = torch::randn({M, 2, 16}, torch::kFloat64);
    EXPECT_LT(max_abs_diff(teach::model::decoder_forward(*d, tgt, mem, pad), d->forward(tgt, mem, {}, {}, pad)), 1e-12)
        << M;
    EXPECT_LT(max_abs_diff(teach::model::decoder_forward(*d, tgt, mem), d->forward(tgt, mem)), 1e-12) << M;
  }
}

TEST(Transformer, TrainingGradientsMatchLibTorch) {
  torch::manual_seed(3);
  auto d = decoder(0.0);
  d->train();
  auto tgt = torch::randn({12, 2, 16}, torch::kFloat64).requires_grad_(true);
  auto mem = torch::randn({1, 2, 16}, torch::kFloat64).requires_grad_(true);
  auto pad = padding({12, 7}, 12);
  auto weights = torch::randn({12, 2, 16}, torch::kFloat64);
  auto grads = [&](bool lean) {
    d->zero_grad();
    tgt.mutable_grad() = at::Tensor(), mem.mutable_grad() = at::Tensor();
    auto out = lean ? teach::model::decoder_forward(*d, tgt, mem, pad) : d->forward(tgt, mem, {}, {}, pad);
    (out * weights).sum().backward();
    std::vector<at::Tensor> g = {tgt.grad().clone(), mem.grad().clone()};
    for (const auto& p : d->parameters()) g.push_back(p.grad().defined() ? p.grad().clone() : torch::zeros_like(p));
    return g;
  };
  const auto lean = grads(true), ref = grads(false);
  ASSERT_EQ(lean.size(), ref.size());
  for (size_t i = 0; i < lean.size(); ++i) EXPECT_LT(max_abs_diff(lean[i], ref[i]), 1e-10) << "gradient " << i;
}

TEST(Transformer, DropoutFollowsTrainingMode) {
  torch::manual_seed(4);
  auto e = encoder(0.5);
  auto x = torch::randn({6, 2, 16}, torch::kFloat64);
  torch::NoGradGuard ng;
  e->train();
  EXPECT_GT(max_abs_diff(teach::model::encoder_forward(*e, x), teach::model::encoder_forward(*e, x)), 1e-3);
  e->eval();
  EXPECT_EQ(max_abs_diff(teach::model::encoder_forward(*e, x), teach::model::encoder_forward(*e, x)), 0.0);
}

}  // namespace
