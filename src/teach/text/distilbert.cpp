#include "teach/text/distilbert.h"

#include <algorithm>
#include <cstring>

#include <nlohmann/json.hpp>

#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/formats/torch_archive.h"
#include "teach/infer/kernels.h"
#include "teach/infer/transformer.h"
#include "teach/infer/weights.h"

namespace teach::text {
namespace {

constexpr float kEps = 1e-12f;  // DistilBERT's LayerNorm eps

int64_t config_int(const nlohmann::json& j, const char* key, int64_t fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_number_integer() || j[key].get<int64_t>() <= 0 || j[key].get<int64_t>() > (int64_t(1) << 24))
    throw Error(where + ": " + key + " is not a positive integer");
  return j[key].get<int64_t>();
}

DistilBertConfig read_config(const std::filesystem::path& file, std::string* package) {
  const std::string where = "DistilBERT config " + file.string();
  const auto j = nlohmann::json::parse(read_input(file, InputKind::text_encoder), nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw Error(where + ": not a JSON object");
  if (j.contains("model_type") && j["model_type"] != "distilbert")
    throw Error(where + ": model_type is " + j["model_type"].dump() + ", not \"distilbert\"");
  if (j.contains("activation") && j["activation"] != "gelu")
    throw Error(where + ": activation " + j["activation"].dump() + " (only \"gelu\" is implemented)");
  DistilBertConfig c;
  c.vocab_size = config_int(j, "vocab_size", c.vocab_size, where);
  c.dim = config_int(j, "dim", c.dim, where);
  c.n_layers = config_int(j, "n_layers", c.n_layers, where);
  c.n_heads = config_int(j, "n_heads", c.n_heads, where);
  c.hidden_dim = config_int(j, "hidden_dim", c.hidden_dim, where);
  c.max_positions = config_int(j, "max_position_embeddings", c.max_positions, where);
  if (c.dim % c.n_heads) throw Error(where + ": dim " + std::to_string(c.dim) + " is not a multiple of n_heads");
  if (c.n_layers > 64) throw Error(where + ": n_layers " + std::to_string(c.n_layers) + " (at most 64)");
  if (c.max_positions < 2) throw Error(where + ": max_position_embeddings under 2");
  if (j.contains("_name_or_path") && j["_name_or_path"].is_string()) *package = j["_name_or_path"].get<std::string>();
  return c;
}

// pytorch_model.bin: its float tensors as an in-memory safetensors image, so both files go
// through one reader and one set of shape checks.
formats::SafeTensors read_torch_weights(const std::filesystem::path& file) {
  auto archive = formats::TorchArchive::open(file, InputKind::torch_archive);
  const auto entries = archive.tensor_dict(archive.root(), "the state dict");
  std::vector<const formats::TorchTensor*> floats;
  for (const auto& [name, t] : entries)
    if (t->dtype == formats::DType::f32 || t->dtype == formats::DType::f64 || t->dtype == formats::DType::f16 ||
        t->dtype == formats::DType::bf16)
      floats.push_back(t);
  archive.load(floats);
  std::vector<std::vector<float>> data;
  std::vector<formats::TensorData> tensors;
  data.reserve(floats.size());
  for (const auto& [name, t] : entries) {
    if (std::find(floats.begin(), floats.end(), t) == floats.end()) continue;  // integer buffers (position_ids)
    data.push_back(archive.f32(*t, t->shape, name));
    tensors.push_back({name, formats::DType::f32, t->shape,
                       std::string_view(reinterpret_cast<const char*>(data.back().data()), data.back().size() * 4)});
  }
  auto image = std::make_shared<std::string>(formats::serialize_safetensors(tensors, {}));
  return formats::SafeTensors::parse(*image, file.string(), image);
}

}  // namespace

struct DistilBertEncoder::Impl {
  std::filesystem::path dir;
  std::string package;
  DistilBertConfig cfg;
  WordPieceTokenizer tokenizer;
  formats::SafeTensors weights;
  std::string prefix;  // "" or "distilbert."
  const float* word = nullptr;
  const float* position = nullptr;
  infer::LayerNorm emb_norm;
  std::vector<infer::EncoderLayer> layers;
  infer::FloatBuffer packed;

  Impl(std::filesystem::path d, DistilBertConfig c, std::string pkg, WordPieceTokenizer t, formats::SafeTensors w)
      : dir(std::move(d)), package(std::move(pkg)), cfg(c), tokenizer(std::move(t)), weights(std::move(w)) {
    if (weights.contains("distilbert.embeddings.word_embeddings.weight")) prefix = "distilbert.";
    if (int64_t(tokenizer.vocab_size()) != cfg.vocab_size)
      throw Error("DistilBERT " + dir.string() + ": vocab.txt has " + std::to_string(tokenizer.vocab_size()) +
                  " pieces, config.json's vocab_size is " + std::to_string(cfg.vocab_size) +
                  " (another model's vocabulary?)");
    const int64_t D = cfg.dim;
    word = weight("embeddings.word_embeddings.weight", {cfg.vocab_size, D});
    position = weight("embeddings.position_embeddings.weight", {cfg.max_positions, D});
    infer::WeightPacker pk(weights);
    emb_norm = pk.norm(prefix + "embeddings.LayerNorm", D, kEps);
    layers.resize(size_t(cfg.n_layers));
    for (int64_t l = 0; l < cfg.n_layers; ++l) {
      const std::string p = prefix + "transformer.layer." + std::to_string(l) + ".";
      auto& L = layers[size_t(l)];
      pk.linear_stacked({p + "attention.q_lin", p + "attention.k_lin", p + "attention.v_lin"}, D, D,
                        &L.self_attn.in_proj);
      pk.linear(p + "attention.out_lin", D, D, &L.self_attn.out_proj);
      L.self_attn.norm = pk.norm(p + "sa_layer_norm", D, kEps);
      L.self_attn.heads = cfg.n_heads;
      pk.linear(p + "ffn.lin1", cfg.hidden_dim, D, &L.ff.linear1);
      pk.linear(p + "ffn.lin2", D, cfg.hidden_dim, &L.ff.linear2);
      L.ff.norm = pk.norm(p + "output_layer_norm", D, kEps);
    }
    packed = pk.pack();
  }

  const float* weight(const std::string& name, const std::vector<int64_t>& shape) const {
    return weights.f32(prefix + name, shape);
  }
};

bool DistilBertEncoder::is_distilbert_dir(const std::filesystem::path& dir) {
  return !dir.empty() && std::filesystem::exists(dir / "config.json");
}

DistilBertEncoder::DistilBertEncoder(const std::filesystem::path& dir) {
  for (const char* f : {"config.json", "vocab.txt"})
    if (!std::filesystem::exists(dir / f))
      throw Error("DistilBERT not found: no " + std::string(f) + " in " + dir.string() +
                  " (a local copy of distilbert-base-uncased: config.json, vocab.txt, model.safetensors)");
  std::string package;
  const auto cfg = read_config(dir / "config.json", &package);
  auto tok = WordPieceTokenizer::load(dir / "vocab.txt");
  formats::SafeTensors w;
  if (std::filesystem::exists(dir / "model.safetensors"))
    w = formats::SafeTensors::open(dir / "model.safetensors", InputKind::weight_shard);
  else if (std::filesystem::exists(dir / "pytorch_model.bin"))
    w = read_torch_weights(dir / "pytorch_model.bin");
  else
    throw Error("DistilBERT " + dir.string() + ": no model.safetensors or pytorch_model.bin");
  impl_ = std::make_unique<Impl>(dir, cfg, std::move(package), std::move(tok), std::move(w));
}

DistilBertEncoder::~DistilBertEncoder() = default;

formats::TextEncoderId DistilBertEncoder::id() const { return {"distilbert", impl_->package, impl_->cfg.dim}; }
int64_t DistilBertEncoder::dim() const { return impl_->cfg.dim; }
const WordPieceTokenizer& DistilBertEncoder::tokenizer() const { return impl_->tokenizer; }
const DistilBertConfig& DistilBertEncoder::config() const { return impl_->cfg; }

const float* DistilBertEncoder::weight(const std::string& name, const std::vector<int64_t>& shape) const {
  return impl_->weight(name, shape);
}

std::vector<std::pair<std::string, std::vector<int64_t>>> DistilBertEncoder::parameters() const {
  const auto& c = impl_->cfg;
  const int64_t D = c.dim;
  std::vector<std::pair<std::string, std::vector<int64_t>>> out = {
      {"embeddings.word_embeddings.weight", {c.vocab_size, D}},
      {"embeddings.position_embeddings.weight", {c.max_positions, D}},
      {"embeddings.LayerNorm.weight", {D}},
      {"embeddings.LayerNorm.bias", {D}}};
  for (int64_t l = 0; l < c.n_layers; ++l) {
    const std::string p = "transformer.layer." + std::to_string(l) + ".";
    for (const char* lin : {"attention.q_lin", "attention.k_lin", "attention.v_lin", "attention.out_lin"})
      out.push_back({p + lin + ".weight", {D, D}}), out.push_back({p + lin + ".bias", {D}});
    out.push_back({p + "sa_layer_norm.weight", {D}}), out.push_back({p + "sa_layer_norm.bias", {D}});
    out.push_back({p + "ffn.lin1.weight", {c.hidden_dim, D}}), out.push_back({p + "ffn.lin1.bias", {c.hidden_dim}});
    out.push_back({p + "ffn.lin2.weight", {D, c.hidden_dim}}), out.push_back({p + "ffn.lin2.bias", {D}});
    out.push_back({p + "output_layer_norm.weight", {D}}), out.push_back({p + "output_layer_norm.bias", {D}});
  }
  return out;
}

std::shared_ptr<const TextFeatures> DistilBertEncoder::encode(const std::string& text, int threads) {
  return encode_ids(impl_->tokenizer.encode(text, impl_->cfg.max_positions), threads);
}

std::shared_ptr<const TextFeatures> DistilBertEncoder::encode_ids(const std::vector<int32_t>& ids, int threads) const {
  const Impl& m = *impl_;
  const int64_t L = int64_t(ids.size()), D = m.cfg.dim;
  if (L > m.cfg.max_positions)
    throw Error(std::to_string(L) + " tokens, over DistilBERT's " + std::to_string(m.cfg.max_positions) + " positions");
  for (int32_t id : ids)
    if (id < 0 || id >= m.cfg.vocab_size)
      throw Error("token id " + std::to_string(id) + " is outside DistilBERT's vocabulary of " +
                  std::to_string(m.cfg.vocab_size));
  auto out = std::make_shared<TextFeatures>();
  out->length = L;
  out->sentence.assign(size_t(D), 0.0f);
  if (L == 0) return out;
  infer::Workspace ws;
  float* x = ws.get(infer::Slot::x, size_t(L * D));
  for (int64_t t = 0; t < L; ++t) {
    const float* w = m.word + int64_t(ids[size_t(t)]) * D;
    const float* p = m.position + t * D;
    for (int64_t i = 0; i < D; ++i) x[t * D + i] = w[i] + p[i];
  }
  m.emb_norm(x, L, D);
  infer::encoder_forward(m.layers, x, 1, L, nullptr, ws, threads);
  out->tokens.assign(x, x + L * D);
  for (int64_t t = 0; t < L; ++t)
    for (int64_t i = 0; i < D; ++i) out->sentence[size_t(i)] += x[t * D + i];
  for (auto& v : out->sentence) v /= float(L);
  return out;
}

}  // namespace teach::text
