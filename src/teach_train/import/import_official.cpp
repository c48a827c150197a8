#include "teach_train/import/import_official.h"

#include <torch/torch.h>

#include <cmath>
#include <map>
#include <set>

#include "teach/core/error.h"
#include "teach/formats/torch_archive.h"
#include "teach/text/distilbert.h"
#include "teach_train/model/model_io.h"

namespace teach::train {
namespace {

using formats::TorchTensor;

constexpr int kListed = 5;  // names listed in a refusal

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }
bool ends_with(const std::string& s, const std::string& p) {
  return s.size() >= p.size() && s.compare(s.size() - p.size(), p.size(), p) == 0;
}

std::string listed(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < size_t(kListed); ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > size_t(kListed)) s += " and " + std::to_string(names.size() - kListed) + " more";
  return s;
}

// The width of dimension `dim` of a tensor, or `fallback` when the key is absent (the key
// check then names it).
int64_t width(const std::map<std::string, const TorchTensor*>& sd, const std::string& key, size_t dim,
              int64_t fallback) {
  const auto it = sd.find(key);
  return it != sd.end() && it->second->shape.size() > dim ? it->second->shape[dim] : fallback;
}

std::vector<double> statistics(const std::filesystem::path& file, int64_t n) {
  auto a = formats::TorchArchive::open(file, InputKind::torch_archive);
  if (a.root().kind != formats::PickleValue::Kind::tensor)
    throw Error(a.name() + ": holds " + a.root().describe() + ", not a tensor of " + std::to_string(n) + " statistics");
  a.load({&a.root().tensor});
  const auto v = a.f32(a.root().tensor, {n}, "the statistics");
  for (float x : v)
    if (!std::isfinite(x)) throw Error(a.name() + ": a statistic that is not finite");
  return {v.begin(), v.end()};
}

}  // namespace

ImportSummary import_official(const std::filesystem::path& ckpt, const std::filesystem::path& distilbert_dir,
                              const std::filesystem::path& stats_dir, const std::filesystem::path& out) {
  ImportSummary sum;
  auto archive = formats::TorchArchive::open(ckpt, InputKind::torch_archive);
  const std::string where = "checkpoint " + ckpt.string();
  const auto& root = archive.root();
  const auto* state = root.get("state_dict");
  if (!state) throw Error(where + ": no state_dict (not a Lightning checkpoint?)");
  std::map<std::string, const TorchTensor*> sd;
  std::map<std::string, const TorchTensor*> text_model;
  for (const auto& [name, t] : archive.tensor_dict(*state, "state_dict")) {
    if (starts_with(name, "textencoder.text_model."))
      text_model[name.substr(23)] = t, ++sum.dropped;
    else if (starts_with(name, "textencoder.motionTransEncoder.") || ends_with(name, ".sequence_pos_encoding.pe"))
      ++sum.dropped;
    else
      sd[name] = t;
  }

  model::ModelConfig cfg;
  cfg.method = Method::teach;
  cfg.latent_dim = width(sd, "textencoder.mu_token", 0, cfg.latent_dim);
  cfg.text_dim = width(sd, "textencoder.projection.1.weight", 1, 768);
  cfg.ff_size = width(sd, "textencoder.seqTransEncoder.layers.0.linear1.weight", 0, cfg.ff_size);
  cfg.nfeats = width(sd, "motiondecoder.final_layer.weight", 0, cfg.nfeats);
  std::set<int64_t> layers;
  for (const auto& [name, t] : sd)
    if (starts_with(name, "textencoder.seqTransEncoder.layers."))
      layers.insert(std::atoll(name.c_str() + std::strlen("textencoder.seqTransEncoder.layers.")));
  if (!layers.empty()) cfg.num_layers = int64_t(layers.size());
  const auto* hp = root.get("hyper_parameters");
  if (hp && hp->find_int("num_heads")) cfg.num_heads = hp->find_int("num_heads")->i;
  if (hp && hp->find_int("hist_frames")) cfg.hist_frames = hp->find_int("hist_frames")->i;
  cfg.motion_branch = false;
  for (const auto& [name, t] : sd) cfg.motion_branch = cfg.motion_branch || starts_with(name, "motionencoder.");
  model::check_config(cfg);

  // The key set, then every shape.
  model::TeachModel m(cfg);
  std::vector<std::string> missing, extra;
  const auto params = m->named_parameters();
  std::set<std::string> expected;
  for (const auto& p : params) {
    expected.insert(p.key());
    if (!sd.count(p.key())) missing.push_back(p.key());
  }
  for (const auto& [name, t] : sd)
    if (!expected.count(name)) extra.push_back(name);
  if (!missing.empty() || !extra.empty())
    throw Error(where + ": not the released TEACH model's parameters (" +
                (missing.empty() ? "" : "missing " + listed(missing)) + (missing.empty() || extra.empty() ? "" : "; ") +
                (extra.empty() ? "" : "unexpected " + listed(extra)) + ")");
  for (const auto& [name, t] : state->entries) {
    if (!ends_with(name->s, ".sequence_pos_encoding.pe")) continue;
    const auto& s = t->tensor.shape;
    if (s.size() != 3 || s[1] != 1 || s[2] != cfg.latent_dim)
      throw Error(where + ": " + name->s + " has shape " + formats::shape_text(s) + ", not [max_len, 1, " +
                  std::to_string(cfg.latent_dim) + "]");
  }

  text::DistilBertEncoder bert(distilbert_dir);
  if (bert.dim() != cfg.text_dim)
    throw Error(where + ": its text projection takes " + std::to_string(cfg.text_dim) +
                "-d features, the DistilBERT in " + distilbert_dir.string() + " gives " + std::to_string(bert.dim()));
  const auto feat_mean = statistics(stats_dir / "rfeats_mean.pt", cfg.nfeats);
  const auto feat_std = statistics(stats_dir / "rfeats_std.pt", cfg.nfeats);

  std::vector<const TorchTensor*> wanted;
  for (const auto& [name, t] : sd) wanted.push_back(t);
  const auto bert_params = bert.parameters();
  for (const auto& [name, shape] : bert_params)
    if (text_model.count(name)) wanted.push_back(text_model[name]);
  archive.load(wanted);

  // The frozen DistilBERT saved in the checkpoint must be the one given.
  for (const auto& [name, shape] : bert_params) {
    const auto it = text_model.find(name);
    if (it == text_model.end()) continue;
    const auto v = archive.f32(*it->second, shape, "textencoder.text_model." + name);
    const float* w = bert.weight(name, shape);
    for (size_t i = 0; i < v.size(); ++i)
      sum.distilbert_max_diff = std::max(sum.distilbert_max_diff, double(std::abs(v[i] - w[i])));
    ++sum.distilbert_checked;
  }
  if (sum.distilbert_max_diff > 1e-6)
    throw Error(where + ": its DistilBERT weights differ from those in " + distilbert_dir.string() + " (max |diff| " +
                std::to_string(sum.distilbert_max_diff) + "): another text encoder");

  {
    torch::NoGradGuard no_grad;
    for (auto& p : m->named_parameters()) {
      const auto shape = p.value().sizes().vec();
      auto v = archive.f32(*sd.at(p.key()), shape, p.key());
      p.value().copy_(torch::from_blob(v.data(), shape, torch::kFloat32));
      ++sum.parameters, sum.numbers += int64_t(v.size());
    }
  }
  m->eval();

  formats::ModelMeta meta;
  meta.config = cfg;
  meta.feat_mean = feat_mean;
  meta.feat_std = feat_std;
  meta.text_encoder = bert.id();
  meta.train = {{"converted_from", ckpt.filename().string()}, {"distilbert_tensors_checked", sum.distilbert_checked}};
  for (const char* k : {"epoch", "global_step"})
    if (const auto* v = root.get(k); v && v->kind == formats::PickleValue::Kind::integer) meta.train[k] = v->i;
  if (const auto* v = root.get("pytorch-lightning_version"); v && v->kind == formats::PickleValue::Kind::string)
    meta.train["pytorch_lightning_version"] = v->s;
  model::save_model_file(out, m, meta);
  return sum;
}

}  // namespace teach::train
