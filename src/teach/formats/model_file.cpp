#include "teach/formats/model_file.h"

#include <cmath>
#include <cstdio>
#include <fstream>

#include "teach/core/error.h"
#include "teach/core/input_file.h"

namespace teach::formats {
namespace {

nlohmann::json parse_json(const std::string& text, const std::string& where) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    throw Error(where + " is not valid JSON");
  }
}

const std::string& need(const std::map<std::string, std::string>& m, const std::string& key, const std::string& where) {
  auto it = m.find(key);
  if (it == m.end()) throw Error(where + ": no '" + key + "' in its metadata (not a teach model file?)");
  return it->second;
}

std::vector<double> parse_stats(const std::string& text, const std::string& where) {
  const auto j = parse_json(text, where);
  if (!j.is_array() || j.size() != 135) throw Error(where + " must be an array of 135 numbers");
  std::vector<double> v;
  for (const auto& x : j) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) throw Error(where + " must hold finite numbers");
    v.push_back(x.get<double>());
  }
  return v;
}

std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string stats_json(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + exact(v[i]);
  return s + "]";
}

bool starts_like_zip(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[4] = {};
  return in.read(magic, 4) && magic[0] == 'P' && magic[1] == 'K' && magic[2] == 3 && magic[3] == 4;
}

}  // namespace

nlohmann::json TextEncoderId::to_json() const { return {{"name", name}, {"package", package}, {"dim", dim}}; }

TextEncoderId TextEncoderId::from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("name") || !j["name"].is_string() || !j.contains("dim") ||
      !j["dim"].is_number_integer())
    throw Error(where + " must be {\"name\": ..., \"package\": ..., \"dim\": ...}");
  TextEncoderId id;
  id.name = j["name"].get<std::string>();
  id.dim = j["dim"].get<int64_t>();
  if (j.contains("package") && j["package"].is_string()) id.package = j["package"].get<std::string>();
  return id;
}

std::string TextEncoderId::describe() const {
  return name + " (" + (package.empty() ? "" : package + ", ") + std::to_string(dim) + "-d)";
}

std::string_view to_string(ActionFrame f) { return f == ActionFrame::travel ? "travel" : "shared"; }

ActionFrame parse_action_frame(const std::string& s, const std::string& where) {
  if (s == "shared") return ActionFrame::shared;
  if (s == "travel") return ActionFrame::travel;
  throw Error(where + ": action_frame must be shared or travel, got '" + printable(s) + "'");
}

ModelMeta parse_model_meta(const std::map<std::string, std::string>& m, const std::string& where) {
  if (need(m, "format", where) != kModelFormat)
    throw Error(where + ": not a teach model file (format '" + printable(m.at("format")) + "')");
  if (need(m, "version", where) != std::to_string(kModelVersion))
    throw Error(where + ": model file version " + printable(m.at("version")) + ", this teach reads version " +
                std::to_string(kModelVersion));
  ModelMeta meta;
  const Method method = parse_method(need(m, "method", where));
  meta.config = model::ModelConfig::from_json(parse_json(need(m, "model_config", where), where + ": model_config"));
  model::set_method(meta.config, method, where);
  meta.feat_mean = parse_stats(need(m, "feat_mean", where), where + ": feat_mean");
  meta.feat_std = parse_stats(need(m, "feat_std", where), where + ": feat_std");
  for (double s : meta.feat_std)
    if (s < 0) throw Error(where + ": feat_std has a negative value");
  try {
    meta.slerp_window = std::stoll(need(m, "slerp_window", where));
    meta.fps = std::stod(need(m, "fps", where));
  } catch (const std::exception&) {
    throw Error(where + ": slerp_window and fps must be numbers");
  }
  if (meta.slerp_window < 0 || meta.slerp_window > 120) throw Error(where + ": slerp_window must be 0..120");
  if (!(meta.fps > 0 && meta.fps <= 1000)) throw Error(where + ": fps must be in (0, 1000]");
  meta.text_encoder = TextEncoderId::from_json(parse_json(need(m, "text_encoder", where), where + ": text_encoder"),
                                               where + ": text_encoder");
  if (meta.text_encoder.dim != meta.config.text_dim)
    throw Error(where + ": its text encoder gives " + std::to_string(meta.text_encoder.dim) +
                "-d features but model_config.text_dim is " + std::to_string(meta.config.text_dim));
  if (auto it = m.find("action_frame"); it != m.end()) meta.action_frame = parse_action_frame(it->second, where);
  if (meta.action_frame != ActionFrame::shared && !meta.config.traits().past_conditioned)
    throw Error(where + ": action_frame travel is for method teach");
  if (auto it = m.find("train"); it != m.end()) meta.train = parse_json(it->second, where + ": train");
  if (auto it = m.find("vocabulary"); it != m.end()) meta.vocabulary.entries = parse_vocabulary(it->second, where);
  return meta;
}

std::map<std::string, std::string> model_meta_strings(const ModelMeta& meta) {
  std::map<std::string, std::string> m = {{"format", kModelFormat},
                                          {"version", std::to_string(kModelVersion)},
                                          {"method", std::string(meta.config.traits().name)},
                                          {"model_config", meta.config.to_json().dump()},
                                          {"feat_mean", stats_json(meta.feat_mean)},
                                          {"feat_std", stats_json(meta.feat_std)},
                                          {"slerp_window", std::to_string(meta.slerp_window)},
                                          {"fps", exact(meta.fps)},
                                          {"text_encoder", meta.text_encoder.to_json().dump()},
                                          {"train", meta.train.dump()}};
  if (meta.action_frame != ActionFrame::shared) m["action_frame"] = std::string(to_string(meta.action_frame));
  if (!meta.vocabulary.empty()) m["vocabulary"] = vocabulary_json(meta.vocabulary.entries);
  return m;
}

ModelFile read_model_file(const std::filesystem::path& path) {
  const std::string where = "model " + path.string();
  if (!std::filesystem::exists(path)) throw Error(where + ": not found");
  check_input_file(path, InputKind::model);  // before the sniff below reads from it
  if (starts_like_zip(path))
    throw Error(where + ": a LibTorch model file of teach 0.1; convert it once with: teach-train convert " +
                path.string() + " -o " + std::filesystem::path(path).replace_extension(".safetensors").string());
  SafeTensors st = SafeTensors::open(path);
  ModelMeta meta = parse_model_meta(st.metadata(), where);
  read_vocabulary_embeddings(st, meta.vocabulary, where);
  return {std::move(meta), std::move(st)};
}

void write_model_file(const std::filesystem::path& path, const ModelMeta& meta,
                      const std::vector<TensorData>& tensors) {
  parse_model_meta(model_meta_strings(meta), "model " + path.string());  // what we write, we can read
  const auto& v = meta.vocabulary;
  check_vocabulary(v, "model " + path.string());
  auto all = tensors;
  if (!v.empty())
    all.push_back({kVocabularyTensor,
                   DType::f32,
                   {int64_t(v.entries.size()), v.dim},
                   std::string_view(reinterpret_cast<const char*>(v.embeddings.data()), v.embeddings.size() * 4)});
  write_safetensors(path, all, model_meta_strings(meta));
}

void check_text_encoder(const ModelMeta& meta, const TextEncoderId& have, const std::string& model_path) {
  const auto& want = meta.text_encoder;
  if (want.name != have.name || want.dim != have.dim ||
      (!want.package.empty() && !have.package.empty() && want.package != have.package))
    throw Error("model " + model_path + " was trained with the text encoder " + want.describe() +
                ", but the one given is " + have.describe() +
                (want.name == "distilbert" ? " (--text-encoder DIR: a local distilbert-base-uncased folder)" : ""));
}

}  // namespace teach::formats
