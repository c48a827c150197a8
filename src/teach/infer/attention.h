// Multi-head scaled dot-product self-attention for the inference path, shared by the TEACH
// transformers and the USE-Lite text encoder.
#pragma once

#include <cstddef>
#include <cstdint>

#include "teach/infer/workspace.h"

namespace teach::infer {

// qkv [B * S, 3 * D]: each row holds q | k | v, heads side by side within each. Sequence b has
// lengths[b] valid positions (null: all S); its keys beyond that are not attended (as a -inf
// padding bias would do), its query rows are computed all the same. q is scaled in place by
// q_scale before the products, as torch does. out [B * S, D] (row stride ldo).
void self_attention(float* qkv, int64_t B, int64_t S, const int64_t* lengths, int64_t D, int64_t heads, float q_scale,
                    float* out, int64_t ldo, Workspace& ws, int threads);

// Scratch of the shared form: packed keys and one score block per thread of the team.
struct AttentionScratch {
  float* kpanels = nullptr;
  float* scores = nullptr;
  static AttentionScratch get(Workspace& ws, int64_t B, int64_t S, int64_t D, int64_t heads, int threads);
};
// The same inside an OpenMP team (kernels.h run_team): every thread of the team calls it.
void self_attention_shared(float* qkv, int64_t B, int64_t S, const int64_t* lengths, int64_t D, int64_t heads,
                           float q_scale, float* out, int64_t ldo, const AttentionScratch& scratch);
// Whether a self-attention of this size is worth a team of threads.
bool attention_wants_threads(int64_t B, int64_t S, int64_t D);

}  // namespace teach::infer
