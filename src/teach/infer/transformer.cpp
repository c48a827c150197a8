#include "teach/infer/transformer.h"

#include <cmath>

#include "teach/infer/attention.h"
#include "teach/infer/kernels.h"

namespace teach::infer {

void LayerNorm::operator()(float* x, int64_t rows, int64_t ld) const {
  const KernelTable& k = kernels();
  for (int64_t r = 0; r < rows; ++r) k.layer_norm(x + r * ld, dim, gamma, beta, eps);
}

void SelfAttentionBlock::operator()(float* x, int64_t B, int64_t S, const int64_t* lengths, Workspace& ws,
                                    int threads) const {
  const int64_t D = out_proj.out, rows = B * S;
  float* qkv = ws.get(Slot::qkv, size_t(rows * 3 * D));
  float* attn = ws.get(Slot::attn, size_t(rows * D));
  in_proj(x, rows, D, qkv, 3 * D, threads);
  self_attention(qkv, B, S, lengths, D, heads, 1.0f / std::sqrt(float(D / heads)), attn, D, ws, threads);
  out_proj(attn, rows, D, x, D, threads, Activation::none, x, D);  // residual fused
  norm(x, rows, D);
}

void FeedForwardBlock::operator()(float* x, int64_t rows, Workspace& ws, int threads) const {
  const int64_t D = linear2.out, F = linear1.out;
  float* h = ws.get(Slot::hidden, size_t(rows * F));
  linear1(x, rows, D, h, F, threads, Activation::gelu);
  linear2(h, rows, F, x, D, threads, Activation::none, x, D);
  norm(x, rows, D);
}

void encoder_forward(const std::vector<EncoderLayer>& layers, float* x, int64_t B, int64_t S, const int64_t* lengths,
                     Workspace& ws, int threads) {
  for (const auto& l : layers) {
    l.self_attn(x, B, S, lengths, ws, threads);
    l.ff(x, B * S, ws, threads);
  }
}

void decoder_forward(const std::vector<DecoderLayer>& layers, float* x, int64_t B, int64_t T, const int64_t* lengths,
                     const float* memory, Workspace& ws, int threads, bool skip_first_self_attn) {
  const int64_t D = layers.empty() ? 0 : layers[0].cross_out.out;
  float* v = ws.get(Slot::aux, size_t(2 * B * D));
  float* c = v + B * D;
  for (size_t i = 0; i < layers.size(); ++i) {
    const auto& l = layers[i];
    if (!(i == 0 && skip_first_self_attn)) l.self_attn(x, B, T, lengths, ws, threads);
    l.cross_v(memory, B, D, v, D, 1);
    l.cross_out(v, B, D, c, D, 1);
    for (int64_t b = 0; b < B; ++b)
      for (int64_t t = 0; t < T; ++t) {
        float* row = x + (b * T + t) * D;
        const float* add = c + b * D;
        for (int64_t j = 0; j < D; ++j) row[j] += add[j];
      }
    l.cross_norm(x, B * T, D);
    l.ff(x, B * T, ws, threads);
  }
}

}  // namespace teach::infer
