#include "teach/infer/weights.h"

namespace teach::infer {

void WeightPacker::linear(const std::string& prefix, int64_t out, int64_t in, Linear* dst) {
  requests_.push_back({st_.f32(prefix + ".weight", {out, in}), st_.f32(prefix + ".bias", {out}), out, in, dst});
}

void WeightPacker::linear_rows(const std::string& weight, const std::string& bias, int64_t rows, int64_t row0,
                               int64_t out, int64_t in, Linear* dst) {
  requests_.push_back({st_.f32(weight, {rows, in}) + row0 * in, st_.f32(bias, {rows}) + row0, out, in, dst});
}

LayerNorm WeightPacker::norm(const std::string& prefix, int64_t dim) {
  return {st_.f32(prefix + ".weight", {dim}), st_.f32(prefix + ".bias", {dim}), dim, 1e-5f};
}

void WeightPacker::encoder_layer(const std::string& p, int64_t d, int64_t ff, int64_t heads, EncoderLayer* dst) {
  linear_rows(p + "self_attn.in_proj_weight", p + "self_attn.in_proj_bias", 3 * d, 0, 3 * d, d,
              &dst->self_attn.in_proj);
  linear(p + "self_attn.out_proj", d, d, &dst->self_attn.out_proj);
  dst->self_attn.norm = norm(p + "norm1", d);
  dst->self_attn.heads = heads;
  linear(p + "linear1", ff, d, &dst->ff.linear1);
  linear(p + "linear2", d, ff, &dst->ff.linear2);
  dst->ff.norm = norm(p + "norm2", d);
}

void WeightPacker::decoder_layer(const std::string& p, int64_t d, int64_t ff, int64_t heads, DecoderLayer* dst) {
  linear_rows(p + "self_attn.in_proj_weight", p + "self_attn.in_proj_bias", 3 * d, 0, 3 * d, d,
              &dst->self_attn.in_proj);
  linear(p + "self_attn.out_proj", d, d, &dst->self_attn.out_proj);
  dst->self_attn.norm = norm(p + "norm1", d);
  dst->self_attn.heads = heads;
  // With one memory element only the value projection of the cross-attention matters.
  st_.f32(p + "multihead_attn.in_proj_weight", {3 * d, d});  // checked whole, used in part
  linear_rows(p + "multihead_attn.in_proj_weight", p + "multihead_attn.in_proj_bias", 3 * d, 2 * d, d, d,
              &dst->cross_v);
  linear(p + "multihead_attn.out_proj", d, d, &dst->cross_out);
  dst->cross_norm = norm(p + "norm2", d);
  linear(p + "linear1", ff, d, &dst->ff.linear1);
  linear(p + "linear2", d, ff, &dst->ff.linear2);
  dst->ff.norm = norm(p + "norm3", d);
}

FloatBuffer WeightPacker::pack() {
  size_t total = 0;
  for (const auto& r : requests_) total += packed_floats(r.out, r.in);
  FloatBuffer arena(total);
  size_t at = 0;
  for (const auto& r : requests_) {
    *r.dst = pack_linear(r.w, r.b, r.out, r.in, arena.data() + at);
    at += packed_floats(r.out, r.in);
  }
  requests_.clear();
  return arena;
}

}  // namespace teach::infer
