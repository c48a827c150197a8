#include "teach_train/model/transformer.h"

#include <torch/torch.h>

#include <cmath>
#include <limits>
#include <vector>

#include "teach/core/error.h"

namespace teach::model {
namespace {

using torch::nn::MultiheadAttentionImpl;

at::Tensor activation(const torch::nn::activation_t& a, const at::Tensor& x) {
  if (c10::get_if<torch::enumtype::kGELU>(&a)) return at::gelu(x);
  if (c10::get_if<torch::enumtype::kReLU>(&a)) return at::relu(x);
  return c10::get<std::function<at::Tensor(const at::Tensor&)>>(a)(x);
}

// linear2(dropout(activation(linear1(h)))) of an encoder or decoder layer.
template <class Layer>
at::Tensor feed_forward(Layer& l, const at::Tensor& h) {
  return l.linear2(l.dropout(activation(l.options.activation(), l.linear1(h))));
}

// [B, S] padding mask -> additive [B*H, 1, S] bias, or undefined when nothing is padded.
at::Tensor padding_bias(const at::Tensor& key_padding_mask, int64_t heads, at::ScalarType dtype) {
  if (!key_padding_mask.defined() || !key_padding_mask.any().item<bool>()) return {};
  const int64_t B = key_padding_mask.size(0), S = key_padding_mask.size(1);
  auto bias = at::zeros({B, S}, key_padding_mask.options().dtype(dtype))
                  .masked_fill(key_padding_mask.to(at::kBool), -std::numeric_limits<double>::infinity());
  return bias.view({B, 1, 1, S}).expand({B, heads, 1, S}).reshape({B * heads, 1, S});
}

// Multi-head attention of queries x [T, B, D] over kv [S, B, D] with the packed in_proj of a
// torch.nn.MultiheadAttention; `self` says kv is x (one projection GEMM instead of two).
at::Tensor attention(MultiheadAttentionImpl& a, const at::Tensor& x, const at::Tensor& kv, bool self,
                     const at::Tensor& bias) {
  const int64_t T = x.size(0), B = x.size(1), D = x.size(2), S = kv.size(0);
  const int64_t H = a.options.num_heads(), hd = D / H;
  const bool training = a.is_training() && a.options.dropout() > 0;
  if (!a._qkv_same_embed_dim || a.bias_k.defined() || a.options.add_zero_attn())
    throw Error("attention: only packed q/k/v projections without extra key/value biases are supported");
  const auto& W = a.in_proj_weight;
  const auto& b = a.in_proj_bias;
  if (S == 1 && !bias.defined() && !training) {
    // Softmax over one key is exactly 1: every query receives that key's value.
    auto v = at::linear(kv, W.narrow(0, 2 * D, D), b.narrow(0, 2 * D, D));  // [1, B, D]
    return a.out_proj->forward(v).expand({T, B, D});
  }
  at::Tensor q, k, v;
  if (self) {
    auto qkv = at::linear(x, W, b).chunk(3, -1);
    q = qkv[0], k = qkv[1], v = qkv[2];
  } else {
    q = at::linear(x, W.narrow(0, 0, D), b.narrow(0, 0, D));
    auto kvp = at::linear(kv, W.narrow(0, D, 2 * D), b.narrow(0, D, 2 * D)).chunk(2, -1);
    k = kvp[0], v = kvp[1];
  }
  auto heads = [&](const at::Tensor& t, int64_t len) { return t.contiguous().view({len, B * H, hd}).transpose(0, 1); };
  q = heads(q * (1.0 / std::sqrt(double(hd))), T);
  k = heads(k, S);
  v = heads(v, S);
  auto kt = k.transpose(1, 2);
  // Queries in blocks of scores [BH, n, S] of at most 4 MiB: the three passes over each block
  // (scores, softmax, weighted sum) run in cache instead of streaming a [BH, T, S] matrix
  // (59 MiB at Joint's 1920 frames, above glibc's mmap ceiling) through memory. Measured best
  // among 0.25 to 16 MiB on the 2-core bench machine (bench/README.md).
  constexpr int64_t budget = int64_t(1) << 20;  // floats
  const int64_t n = std::max<int64_t>(1, std::min<int64_t>(T, budget / std::max<int64_t>(1, B * H * S)));
  std::vector<at::Tensor> parts;
  for (int64_t t0 = 0; t0 < T; t0 += n) {
    auto qb = q.narrow(1, t0, std::min(n, T - t0));
    auto scores = bias.defined() ? at::baddbmm(bias, qb, kt) : at::bmm(qb, kt);  // [BH, n, S]
    auto w = at::softmax(scores, -1);
    if (training) w = at::dropout(w, a.options.dropout(), true);
    parts.push_back(at::bmm(w, v));
  }
  auto out = (parts.size() == 1 ? parts[0] : at::cat(parts, 1)).transpose(0, 1).contiguous().view({T, B, D});
  return a.out_proj->forward(out);
}

}  // namespace

at::Tensor encoder_forward(torch::nn::TransformerEncoderImpl& stack, const at::Tensor& x,
                           const at::Tensor& key_padding_mask) {
  const auto bias = padding_bias(key_padding_mask, stack.options.encoder_layer()->options.nhead(), x.scalar_type());
  auto h = x;
  for (const auto& m : *stack.layers) {
    auto& l = *m->as<torch::nn::TransformerEncoderLayerImpl>();
    h = l.norm1(h + l.dropout1(attention(*l.self_attn, h, h, true, bias)));
    h = l.norm2(h + l.dropout2(feed_forward(l, h)));
  }
  return stack.norm.is_empty() ? h : stack.norm.forward(h);
}

at::Tensor decoder_forward(torch::nn::TransformerDecoderImpl& stack, const at::Tensor& tgt, const at::Tensor& memory,
                           const at::Tensor& tgt_key_padding_mask) {
  const auto bias =
      padding_bias(tgt_key_padding_mask, stack.options.decoder_layer()->options.nhead(), tgt.scalar_type());
  auto h = tgt;
  for (const auto& m : *stack.layers) {
    auto& l = *m->as<torch::nn::TransformerDecoderLayerImpl>();
    h = l.norm1(h + l.dropout1(attention(*l.self_attn, h, h, true, bias)));
    h = l.norm2(h + l.dropout2(attention(*l.multihead_attn, h, memory, false, {})));
    h = l.norm3(h + l.dropout3(feed_forward(l, h)));
  }
  return stack.norm.is_empty() ? h : stack.norm.forward(h);
}

}  // namespace teach::model
