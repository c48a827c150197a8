// Forward passes over torch.nn's sequence-first, post-norm transformer stacks, computed from
// the stacks' own parameters (so checkpoints and parameter names are unchanged). LibTorch's C++
// MultiheadAttention always builds the head-averaged attention weights, masks in a separate
// masked_fill pass and projects queries even for a one-element memory; with the full [H, T, T]
// score matrix streamed through memory, Joint's 1920-frame decode was 1.9x slower than PyTorch
// eager. Here: scores = baddbmm(padding bias, q, k^T) (no bias when nothing is padded), softmax,
// bmm, in blocks of queries that fit in cache; no weights returned; cross-attention over a
// single memory element is its value projection, exactly (softmax over one key is 1). Dropout
// follows each module's training mode.
#pragma once

#include <torch/nn/modules/transformer.h>

namespace teach::model {

// x [S, B, D]; key_padding_mask [B, S], true = padding, or undefined.
at::Tensor encoder_forward(torch::nn::TransformerEncoderImpl& stack, const at::Tensor& x,
                           const at::Tensor& key_padding_mask = {});

// tgt [T, B, D], memory [M, B, D]; tgt_key_padding_mask [B, T], true = padding, or undefined.
at::Tensor decoder_forward(torch::nn::TransformerDecoderImpl& stack, const at::Tensor& tgt, const at::Tensor& memory,
                           const at::Tensor& tgt_key_padding_mask = {});

}  // namespace teach::model
