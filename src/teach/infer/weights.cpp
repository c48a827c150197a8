#include "teach/infer/weights.h"

#include <algorithm>

namespace teach::infer {

void WeightPacker::linear(const std::string& prefix, int64_t out, int64_t in, Linear* dst) {
  requests_.push_back({{{st_.f32(prefix + ".weight", {out, in}), st_.f32(prefix + ".bias", {out})}}, out, in, dst});
}

void WeightPacker::linear_stacked(const std::vector<std::string>& prefixes, int64_t out_each, int64_t in, Linear* dst) {
  Request r{{}, out_each * int64_t(prefixes.size()), in, dst};
  for (const auto& p : prefixes)
    r.parts.emplace_back(st_.f32(p + ".weight", {out_each, in}), st_.f32(p + ".bias", {out_each}));
  requests_.push_back(std::move(r));
}

void WeightPacker::linear_rows(const std::string& weight, const std::string& bias, int64_t rows, int64_t row0,
                               int64_t out, int64_t in, Linear* dst) {
  requests_.push_back({{{st_.f32(weight, {rows, in}) + row0 * in, st_.f32(bias, {rows}) + row0}}, out, in, dst});
}

LayerNorm WeightPacker::norm(const std::string& prefix, int64_t dim, float eps) {
  return {st_.f32(prefix + ".weight", {dim}), st_.f32(prefix + ".bias", {dim}), dim, eps};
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

namespace {

// A stacked layer's rows are gathered first and its biases kept in the arena after its panels
// (in whole 64-byte lines, so the next panels stay aligned).
size_t stacked_bias_floats(size_t parts, int64_t out) { return parts > 1 ? size_t(out + 15) / 16 * 16 : 0; }
}  // namespace

FloatBuffer WeightPacker::pack() {
  size_t total = 0;
  for (const auto& r : requests_) total += packed_floats(r.out, r.in) + stacked_bias_floats(r.parts.size(), r.out);
  FloatBuffer arena(total);
  size_t at = 0;
  std::vector<float> rows;
  for (const auto& r : requests_) {
    float* dst = arena.data() + at;
    at += packed_floats(r.out, r.in);
    if (r.parts.size() == 1) {
      *r.dst = pack_linear(r.parts[0].first, r.parts[0].second, r.out, r.in, dst);
      continue;
    }
    const int64_t each = r.out / int64_t(r.parts.size());
    rows.resize(size_t(r.out * r.in));
    float* bias = arena.data() + at;
    at += stacked_bias_floats(r.parts.size(), r.out);
    for (size_t p = 0; p < r.parts.size(); ++p) {
      std::copy(r.parts[p].first, r.parts[p].first + each * r.in,
                rows.begin() + std::ptrdiff_t(int64_t(p) * each * r.in));
      std::copy(r.parts[p].second, r.parts[p].second + each, bias + int64_t(p) * each);
    }
    *r.dst = pack_linear(rows.data(), bias, r.out, r.in, dst);
  }
  requests_.clear();
  return arena;
}

}  // namespace teach::infer
