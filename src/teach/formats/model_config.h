// The TEACH / TEMOS model hyper-parameters (DEFINITIONS §4) and their JSON form, as training
// configs, checkpoints and model files carry them. No torch: teach_core compiles this, the
// fuzz target of checkpoint headers runs it.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace teach::model {

struct ModelConfig {
  std::string kind = "teach";  // "teach" (past-conditioned) or "temos" (Independent / Joint)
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
  bool is_teach() const { return kind == "teach"; }
};

// Throws teach::Error("model config: ...") unless the sizes, kind and dropout are usable.
void check_config(const ModelConfig& c);

}  // namespace teach::model
