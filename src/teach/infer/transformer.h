// torch.nn.TransformerEncoder / TransformerDecoder stacks (sequence of post-norm layers with
// GELU, as TEACH/TEMOS use them) for inference, on [B * S, D] row-major activations.
// The decoder's memory is one element per sequence (TEACH's latent z): softmax over one key is
// exactly 1, so cross-attention is out_proj(v_proj(z)), one vector per sequence added to
// every query row.
#pragma once

#include <cstdint>
#include <vector>

#include "teach/infer/linear.h"
#include "teach/infer/workspace.h"

namespace teach::infer {

struct LayerNorm {
  const float* gamma = nullptr;
  const float* beta = nullptr;
  int64_t dim = 0;
  float eps = 1e-5f;
  // In place on `rows` rows of row stride ld.
  void operator()(float* x, int64_t rows, int64_t ld) const;
};

// x <- norm(x + out_proj(self_attention(in_proj(x)))): the first half of an encoder layer.
struct SelfAttentionBlock {
  Linear in_proj, out_proj;  // [3D <- D] packed q, k, v; [D <- D]
  LayerNorm norm;
  int64_t heads = 0;
  void operator()(float* x, int64_t B, int64_t S, const int64_t* lengths, Workspace& ws, int threads) const;
};

// x <- norm(x + linear2(gelu(linear1(x)))).
struct FeedForwardBlock {
  Linear linear1, linear2;
  LayerNorm norm;
  void operator()(float* x, int64_t rows, Workspace& ws, int threads) const;
};

struct EncoderLayer {
  SelfAttentionBlock self_attn;
  FeedForwardBlock ff;
};

struct DecoderLayer {
  SelfAttentionBlock self_attn;
  Linear cross_v, cross_out;  // the memory's value projection (rows 2D..3D of in_proj), out_proj
  LayerNorm cross_norm;
  FeedForwardBlock ff;
};

// x [B * S, D] in place through every layer.
void encoder_forward(const std::vector<EncoderLayer>& layers, float* x, int64_t B, int64_t S, const int64_t* lengths,
                     Workspace& ws, int threads);

// x [B * T, D] queries in place; memory [B, D]. With `skip_first_self_attn`, x already holds
// the output of layer 0's self-attention block (cached by the caller where it is constant).
void decoder_forward(const std::vector<DecoderLayer>& layers, float* x, int64_t B, int64_t T, const int64_t* lengths,
                     const float* memory, Workspace& ws, int threads, bool skip_first_self_attn = false);

}  // namespace teach::infer
