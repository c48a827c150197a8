#include "teach/formats/train_config.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/formats/model_file.h"

namespace teach::train {
namespace {

template <typename T>
void read_key(const nlohmann::json& j, const char* key, T& out) {
  if (!j.contains(key)) return;
  try {
    out = j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(std::string("train config: '") + key + "' has the wrong type");
  }
}

}  // namespace

std::string DeviceSpec::str() const {
  if (kind == DeviceKind::cpu) return "cpu";
  return index < 0 ? "cuda" : "cuda:" + std::to_string(index);
}

DeviceSpec parse_device(const std::string& s) {
  if (s == "cpu") return {};
  if (s == "cuda") return {DeviceKind::cuda, -1};
  const std::string prefix = "cuda:";
  const std::string n = s.rfind(prefix, 0) == 0 ? s.substr(prefix.size()) : "";
  if (!n.empty() && n.size() <= 3 && std::all_of(n.begin(), n.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return {DeviceKind::cuda, std::stoi(n)};
  throw Error("unknown device '" + printable(s) + "' (known: cpu, cuda, cuda:N)");
}

std::string_view to_string(Precision p) { return p == Precision::bf16 ? "bf16" : "fp32"; }

Precision parse_precision(const std::string& s) {
  if (s == "fp32") return Precision::fp32;
  if (s == "bf16") return Precision::bf16;
  throw Error("unknown precision '" + printable(s) + "' (known: fp32, bf16)");
}

std::string_view to_string(LrSchedule s) { return s == LrSchedule::cosine ? "cosine" : "constant"; }

LrSchedule parse_lr_schedule(const std::string& s) {
  if (s == "constant") return LrSchedule::constant;
  if (s == "cosine") return LrSchedule::cosine;
  throw Error("train config: lr_schedule must be constant or cosine, got '" + printable(s) + "'");
}

double TrainConfig::lr_at(int64_t step) const {
  if (lr_schedule == LrSchedule::constant || steps <= 0) return lr;
  const double done = std::clamp(static_cast<double>(step) / static_cast<double>(steps), 0.0, 1.0);
  return lr * 0.5 * (1.0 + std::cos(std::numbers::pi * done));
}

std::string_view to_string(Facing f) { return f == Facing::travel ? "travel" : "heading"; }

Facing parse_facing(const std::string& s) {
  if (s == "heading") return Facing::heading;
  if (s == "travel") return Facing::travel;
  throw Error("train config: facing must be heading or travel, got '" + printable(s) + "'");
}

nlohmann::json TrainConfig::to_json() const {
  return {{"method", std::string(model.traits().name)},
          {"model", model.to_json()},
          {"batch_size", batch_size},
          {"lr", lr},
          {"lr_schedule", std::string(to_string(lr_schedule))},
          {"weight_decay", weight_decay},
          {"steps", steps},
          {"log_every", log_every},
          {"val_every", val_every},
          {"checkpoint_every", checkpoint_every},
          {"val_batches", val_batches},
          {"max_frames", max_frames},
          {"kl_weight", kl_weight},
          {"latent_weight", latent_weight},
          {"text_recons_weight", text_recons_weight},
          {"velocity_weight", velocity_weight},
          {"ema_decay", ema_decay},
          {"paraphrase_share", paraphrase_share},
          {"facing", std::string(to_string(facing))},
          {"action_frame", std::string(formats::to_string(action_frame))},
          {"seed", seed},
          {"device", device.str()},
          {"precision", std::string(to_string(precision))}};
}

TrainConfig TrainConfig::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("train config: expected a JSON object");
  static const std::vector<std::string> known = {
      "method",           "model",       "batch_size",   "lr",
      "weight_decay",     "steps",       "log_every",    "val_every",
      "checkpoint_every", "val_batches", "max_frames",   "seed",
      "device",           "precision",   "comment",      "kl_weight",
      "latent_weight",    "facing",      "action_frame", "text_recons_weight",
      "velocity_weight",  "lr_schedule", "ema_decay",    "paraphrase_share"};
  for (const auto& [k, v] : j.items())
    if (std::find(known.begin(), known.end(), k) == known.end())
      throw Error("train config: unknown key '" + printable(k) + "'");
  TrainConfig c;
  std::string method_name(traits(Method::teach).name);
  read_key(j, "method", method_name);
  Method method;
  try {
    method = parse_method(method_name);
  } catch (const Error& e) {
    throw Error(std::string("train config: ") + e.what());
  }
  if (j.contains("model") && !j["model"].is_object()) throw Error("train config: 'model' must be a JSON object");
  nlohmann::json m = j.value("model", nlohmann::json::object());
  m["kind"] = std::string(traits(method).kind);  // the method decides the architecture
  c.model = model::ModelConfig::from_json(m);
  model::set_method(c.model, method, "train config");
  read_key(j, "batch_size", c.batch_size);
  read_key(j, "lr", c.lr);
  std::string lr_schedule(to_string(c.lr_schedule));
  read_key(j, "lr_schedule", lr_schedule);
  c.lr_schedule = parse_lr_schedule(lr_schedule);
  read_key(j, "weight_decay", c.weight_decay);
  read_key(j, "steps", c.steps);
  read_key(j, "log_every", c.log_every);
  read_key(j, "val_every", c.val_every);
  read_key(j, "checkpoint_every", c.checkpoint_every);
  read_key(j, "val_batches", c.val_batches);
  read_key(j, "max_frames", c.max_frames);
  read_key(j, "seed", c.seed);
  read_key(j, "kl_weight", c.kl_weight);
  read_key(j, "latent_weight", c.latent_weight);
  read_key(j, "text_recons_weight", c.text_recons_weight);
  read_key(j, "velocity_weight", c.velocity_weight);
  read_key(j, "ema_decay", c.ema_decay);
  read_key(j, "paraphrase_share", c.paraphrase_share);
  std::string facing(to_string(c.facing));
  read_key(j, "facing", facing);
  c.facing = parse_facing(facing);
  std::string action_frame(formats::to_string(c.action_frame));
  read_key(j, "action_frame", action_frame);
  c.action_frame = formats::parse_action_frame(action_frame, "train config");
  if (c.action_frame != ActionFrame::shared && !c.model.traits().past_conditioned)
    throw Error("train config: action_frame travel is for method teach (the baselines have one action per motion)");
  std::string device = c.device.str(), precision(to_string(c.precision));
  read_key(j, "device", device);
  read_key(j, "precision", precision);
  c.device = parse_device(device);
  c.precision = parse_precision(precision);
  if (c.batch_size < 1 || c.batch_size > 4096) throw Error("train config: batch_size must be 1..4096");
  if (!(c.lr > 0 && c.lr < 1)) throw Error("train config: lr must be in (0, 1)");
  if (c.steps < 0 || c.log_every < 1 || c.val_every < 1 || c.checkpoint_every < 1 || c.val_batches < 1)
    throw Error("train config: steps must be >= 0 and the *_every / val_batches values >= 1");
  if (!(c.ema_decay >= 0 && c.ema_decay < 1)) throw Error("train config: ema_decay must be in [0, 1)");
  if (!(c.paraphrase_share >= 0 && c.paraphrase_share <= 1))
    throw Error("train config: paraphrase_share must be in [0, 1]");
  if (c.max_frames < 16) throw Error("train config: max_frames must be at least 16");
  for (const auto& [name, weight] : {std::pair<const char*, double>{"kl_weight", c.kl_weight},
                                     {"latent_weight", c.latent_weight},
                                     {"text_recons_weight", c.text_recons_weight},
                                     {"velocity_weight", c.velocity_weight}})
    if (!(weight >= 0 && weight <= 1e3)) throw Error(std::string("train config: ") + name + " must be in [0, 1000]");
  return c;
}

void TrainConfig::apply_set(nlohmann::json& j, const std::string& a) {
  const auto eq = a.find('=');
  if (eq == std::string::npos || eq == 0) throw Error("--set: expected key=value, got '" + a + "'");
  const std::string key = a.substr(0, eq), value = a.substr(eq + 1);
  nlohmann::json v;
  try {
    v = nlohmann::json::parse(value);
  } catch (const nlohmann::json::exception&) {
    v = value;  // a bare word is a string
  }
  nlohmann::json* node = &j;
  std::stringstream ss(key);
  std::vector<std::string> parts;
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!node->contains(parts[i])) (*node)[parts[i]] = nlohmann::json::object();
    node = &(*node)[parts[i]];
    if (!node->is_object()) throw Error("--set: '" + key + "' does not name a nested key");
  }
  (*node)[parts.back()] = v;
}

TrainConfig load_train_config(const std::filesystem::path& path, const std::vector<std::string>& sets) {
  const std::string text = read_input(path, InputKind::config);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error("train config: " + path.string() + ": invalid JSON");
  }
  for (const auto& s : sets) TrainConfig::apply_set(j, s);
  return TrainConfig::from_json(j);
}

}  // namespace teach::train
