#include "teach/formats/model_config.h"

#include "teach/core/error.h"

namespace teach::model {
namespace {

// The first method of that architecture (core/method.h's row order: teach, independent).
Method method_of_kind(const std::string& kind) {
  for (const auto& t : kMethodTraits)
    if (t.kind == kind) return t.id;
  throw Error("model config: kind must be \"teach\" or \"temos\", got \"" + printable(kind) + "\"");
}

}  // namespace

void set_method(ModelConfig& c, Method m, const std::string& where) {
  if (traits(m).kind != c.traits().kind)
    throw Error(where + ": method " + std::string(traits(m).name) + " needs a model of kind " +
                std::string(traits(m).kind));
  c.method = m;
}

void check_config(const ModelConfig& c) {
  auto positive = [](int64_t v, const char* name) {
    if (v < 1 || v > 100000)
      throw Error(std::string("model config: ") + name + " must be a positive size, got " + std::to_string(v));
  };
  positive(c.nfeats, "nfeats"), positive(c.text_dim, "text_dim"), positive(c.latent_dim, "latent_dim");
  positive(c.ff_size, "ff_size"), positive(c.num_layers, "num_layers"), positive(c.num_heads, "num_heads");
  if (c.latent_dim % c.num_heads != 0) throw Error("model config: latent_dim must be divisible by num_heads");
  if (!(c.dropout >= 0 && c.dropout < 1)) throw Error("model config: dropout must be in [0, 1)");
  if (c.traits().past_conditioned && (c.hist_frames < 1 || c.hist_frames > 1000))
    throw Error("model config: hist_frames must be 1..1000");
}

nlohmann::json ModelConfig::to_json() const {
  return {{"kind", traits().kind},         {"nfeats", nfeats},   {"text_dim", text_dim},
          {"latent_dim", latent_dim},      {"ff_size", ff_size}, {"num_layers", num_layers},
          {"num_heads", num_heads},        {"dropout", dropout}, {"hist_frames", hist_frames},
          {"motion_branch", motion_branch}};
}

ModelConfig ModelConfig::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("model config: expected a JSON object");
  ModelConfig c;
  for (const auto& [k, v] : j.items()) {
    try {
      if (k == "kind")
        c.method = method_of_kind(v.get<std::string>());
      else if (k == "nfeats")
        c.nfeats = v.get<int64_t>();
      else if (k == "text_dim")
        c.text_dim = v.get<int64_t>();
      else if (k == "latent_dim")
        c.latent_dim = v.get<int64_t>();
      else if (k == "ff_size")
        c.ff_size = v.get<int64_t>();
      else if (k == "num_layers")
        c.num_layers = v.get<int64_t>();
      else if (k == "num_heads")
        c.num_heads = v.get<int64_t>();
      else if (k == "dropout")
        c.dropout = v.get<double>();
      else if (k == "hist_frames")
        c.hist_frames = v.get<int64_t>();
      else if (k == "motion_branch")
        c.motion_branch = v.get<bool>();
      else
        throw Error("model config: unknown key '" + printable(k) + "'");
    } catch (const nlohmann::json::exception&) {
      throw Error("model config: '" + printable(k) + "' has the wrong type");
    }
  }
  check_config(c);
  return c;
}

}  // namespace teach::model
