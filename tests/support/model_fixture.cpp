#include "model_fixture.h"

#include <cmath>

#include "teach/core/random.h"

namespace teach::test {

std::vector<std::pair<std::string, std::vector<int64_t>>> parameter_shapes(const model::ModelConfig& c) {
  const int64_t D = c.latent_dim, F = c.ff_size;
  std::vector<std::pair<std::string, std::vector<int64_t>>> out;
  auto layer = [&](const std::string& p, bool decoder) {
    out.push_back({p + "self_attn.in_proj_weight", {3 * D, D}});
    out.push_back({p + "self_attn.in_proj_bias", {3 * D}});
    out.push_back({p + "self_attn.out_proj.weight", {D, D}});
    out.push_back({p + "self_attn.out_proj.bias", {D}});
    if (decoder) {
      out.push_back({p + "multihead_attn.in_proj_weight", {3 * D, D}});
      out.push_back({p + "multihead_attn.in_proj_bias", {3 * D}});
      out.push_back({p + "multihead_attn.out_proj.weight", {D, D}});
      out.push_back({p + "multihead_attn.out_proj.bias", {D}});
    }
    out.push_back({p + "linear1.weight", {F, D}});
    out.push_back({p + "linear1.bias", {F}});
    out.push_back({p + "linear2.weight", {D, F}});
    out.push_back({p + "linear2.bias", {D}});
    for (const char* n : {"norm1", "norm2", "norm3"}) {
      if (!decoder && std::string(n) == "norm3") continue;
      out.push_back({p + n + ".weight", {D}});
      out.push_back({p + n + ".bias", {D}});
    }
  };
  out.push_back({"textencoder.projection.1.weight", {D, c.text_dim}});
  out.push_back({"textencoder.projection.1.bias", {D}});
  out.push_back({"textencoder.mu_token", {D}});
  out.push_back({"textencoder.logvar_token", {D}});
  if (c.traits().past_conditioned) {
    out.push_back({"textencoder.seperation_token", {D}});
    out.push_back({"textencoder.skel_embedding.weight", {D, c.nfeats}});
    out.push_back({"textencoder.skel_embedding.bias", {D}});
  }
  for (int64_t l = 0; l < c.num_layers; ++l)
    layer("textencoder.seqTransEncoder.layers." + std::to_string(l) + ".", false);
  if (c.motion_branch) {
    out.push_back({"motionencoder.skel_embedding.weight", {D, c.nfeats}});
    out.push_back({"motionencoder.skel_embedding.bias", {D}});
    out.push_back({"motionencoder.mu_token", {D}});
    out.push_back({"motionencoder.logvar_token", {D}});
    for (int64_t l = 0; l < c.num_layers; ++l)
      layer("motionencoder.seqTransEncoder.layers." + std::to_string(l) + ".", false);
  }
  for (int64_t l = 0; l < c.num_layers; ++l)
    layer("motiondecoder.seqTransDecoder.layers." + std::to_string(l) + ".", true);
  out.push_back({"motiondecoder.final_layer.weight", {c.nfeats, D}});
  out.push_back({"motiondecoder.final_layer.bias", {c.nfeats}});
  return out;
}

model::ModelConfig tiny_config(Method method, int64_t text_dim) {
  model::ModelConfig c;
  c.method = method;
  c.text_dim = text_dim, c.latent_dim = 16, c.ff_size = 32, c.num_layers = 1, c.num_heads = 2, c.dropout = 0.1;
  return c;
}

formats::ModelMeta random_meta(const model::ModelConfig& c, Method method, const formats::TextEncoderId& text) {
  formats::ModelMeta meta;
  meta.config = c;
  meta.config.method = method;
  meta.feat_mean.assign(135, 0.0);
  meta.feat_std.assign(135, 0.1);
  meta.feat_mean[0] = 0.9;  // a standing height
  meta.text_encoder = text;
  meta.train = {{"fixture", "random weights"}};
  return meta;
}

void write_random_model(const std::filesystem::path& path, const model::ModelConfig& c, Method method,
                        const formats::TextEncoderId& text, uint64_t seed, ActionFrame action_frame) {
  NormalStream noise(seed);
  std::vector<std::vector<float>> values;
  std::vector<formats::TensorData> tensors;
  for (const auto& [name, shape] : parameter_shapes(c)) {
    int64_t n = 1;
    for (auto d : shape) n *= d;
    const bool norm_weight = name.find(".norm") != std::string::npos && name.ends_with(".weight");
    const double scale = shape.size() == 2 ? 1.0 / std::sqrt(double(shape[1])) : 0.1;
    std::vector<float> v(static_cast<size_t>(n));
    for (auto& x : v) x = float((norm_weight ? 1.0 : 0.0) + scale * noise.next());
    values.push_back(std::move(v));
    tensors.push_back({name, formats::DType::f32, shape,
                       std::string_view(reinterpret_cast<const char*>(values.back().data()), size_t(n) * 4)});
  }
  auto meta = random_meta(c, method, text);
  meta.action_frame = action_frame;
  formats::write_model_file(path, meta, tensors);
}

}  // namespace teach::test
