// The TEACH / TEMOS model hyper-parameters (DEFINITIONS §4) and their JSON form, as training
// configs, checkpoints and model files carry them. No torch: teach_core compiles this, the
// fuzz target of checkpoint headers runs it.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "teach/core/method.h"

namespace teach::model {

struct ModelConfig {
  // The method the network is built for. Its JSON form is the released "kind" (the
  // architecture, MethodTraits::kind): "temos" alone reads as Independent, and whoever holds the
  // method's own key (model files, training configs) sets Joint.
  Method method = Method::teach;
  int64_t nfeats = 135;
  int64_t text_dim = 512;  // width of the language model's token features
  int64_t latent_dim = 256;
  int64_t ff_size = 1024;
  int64_t num_layers = 6;
  int64_t num_heads = 4;
  double dropout = 0.1;
  int64_t hist_frames = 5;    // P: past frames given to the text encoder (TEACH)
  bool motion_branch = true;  // the motion encoder (training only)

  nlohmann::json to_json() const;
  static ModelConfig from_json(const nlohmann::json& j);  // unknown keys are errors
  const MethodTraits& traits() const { return teach::traits(method); }
  int64_t past_frames() const { return teach::past_frames(method, hist_frames); }  // P, or 0
};

// Sets the method that a file's or a config's own key names; where: "model x.safetensors: ...".
// Throws unless its architecture is the config's kind (a "teach" network cannot run as Joint).
void set_method(ModelConfig& c, Method m, const std::string& where);

// Throws teach::Error("model config: ...") unless the sizes and dropout are usable.
void check_config(const ModelConfig& c);

}  // namespace teach::model
