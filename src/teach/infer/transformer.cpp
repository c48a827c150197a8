#include "teach/infer/transformer.h"

#include <cmath>

#include "teach/infer/attention.h"
#include "teach/infer/kernels.h"

namespace teach::infer {

namespace {

// Layer norm of every row, the rows shared by the team (serial outside one).
void layer_norm_shared(const LayerNorm& n, float* x, int64_t rows, int64_t ld) {
  const KernelTable& k = kernels();
#pragma omp for schedule(static)
  for (int64_t r = 0; r < rows; ++r) k.layer_norm(x + r * ld, n.dim, n.gamma, n.beta, n.eps);
}

// A block's team: its threads when its products are worth them (~0.1 MFLOP and more).
int team_size(int threads, int64_t rows, int64_t D) { return rows * D * D >= (int64_t(1) << 16) ? threads : 1; }

}  // namespace

void LayerNorm::operator()(float* x, int64_t rows, int64_t ld) const { layer_norm_shared(*this, x, rows, ld); }

// One team for the whole block: the projections' tiles, the attention tasks and the norm's rows
// are shared, with a barrier after each step instead of a fork and a join.
void SelfAttentionBlock::operator()(float* x, int64_t B, int64_t S, const int64_t* lengths, Workspace& ws,
                                    int threads) const {
  const int64_t D = out_proj.out, rows = B * S;
  float* qkv = ws.get(Slot::qkv, size_t(rows * 3 * D));
  float* attn = ws.get(Slot::attn, size_t(rows * D));
  const int nt = team_size(threads, rows, D);
  const auto scratch = AttentionScratch::get(ws, B, S, D, heads, nt);
  const int64_t head_dim = D / heads;  // whole: heads divides D
  const float scale = 1.0f / std::sqrt(float(head_dim));
  run_team(nt, [&] {
    in_proj.shared(x, rows, D, qkv, 3 * D);
    self_attention_shared(qkv, B, S, lengths, D, heads, scale, attn, D, scratch);
    out_proj.shared(attn, rows, D, x, D, Activation::none, x, D);  // residual fused
    layer_norm_shared(norm, x, rows, D);
  });
}

void FeedForwardBlock::operator()(float* x, int64_t rows, Workspace& ws, int threads) const {
  const int64_t D = linear2.out, F = linear1.out;
  float* h = ws.get(Slot::hidden, size_t(rows * F));
  run_team(team_size(threads, rows, D), [&] {
    linear1.shared(x, rows, D, h, F, Activation::gelu);
    linear2.shared(h, rows, F, x, D, Activation::none, x, D);
    layer_norm_shared(norm, x, rows, D);
  });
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
    // x += the memory's attention output (one vector per sequence), then the norm: one team
    // with the feed-forward block's work.
    const int64_t rows = B * T, F = l.ff.linear1.out;
    float* h = ws.get(Slot::hidden, size_t(rows * F));
    run_team(team_size(threads, rows, D), [&] {
      const KernelTable& k = kernels();
#pragma omp for schedule(static)
      for (int64_t r = 0; r < rows; ++r) {
        float* row = x + r * D;
        const float* add = c + (r / T) * D;
        for (int64_t j = 0; j < D; ++j) row[j] += add[j];
        k.layer_norm(row, D, l.cross_norm.gamma, l.cross_norm.beta, l.cross_norm.eps);
      }
      l.ff.linear1.shared(x, rows, D, h, F, Activation::gelu);
      l.ff.linear2.shared(h, rows, F, x, D, Activation::none, x, D);
      layer_norm_shared(l.ff.norm, x, rows, D);
    });
  }
}

}  // namespace teach::infer
