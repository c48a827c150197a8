// Training configs (configs/*.json, `teach train --config ... --set key=value`) and the copy a
// checkpoint carries. No torch: teach_core compiles this, the fuzz target of checkpoint
// headers runs it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/core/enums.h"
#include "teach/formats/model_config.h"

namespace teach::train {

// Where training runs ("cpu", "cuda", "cuda:N"); parsed here so configs are checked without torch.
enum class DeviceKind { cpu, cuda };
struct DeviceSpec {
  DeviceKind kind = DeviceKind::cpu;
  int index = -1;  // cuda: -1 = the current device
  std::string str() const;
  bool operator==(const DeviceSpec&) const = default;
};
DeviceSpec parse_device(const std::string& s);

// bf16 is autocast on CUDA only (refused on CPU: not measured to help there).
enum class Precision { fp32, bf16 };
std::string_view to_string(Precision p);
Precision parse_precision(const std::string& s);

// How the learning rate moves over a run: held at `lr` (released), or a half cosine from `lr`
// at step 0 to 0 at `steps`, which lets the last steps settle instead of hopping at full size.
enum class LrSchedule { constant, cosine };
std::string_view to_string(LrSchedule s);
LrSchedule parse_lr_schedule(const std::string& s);

std::string_view to_string(Facing f);
Facing parse_facing(const std::string& s);

struct TrainConfig {
  model::ModelConfig model;  // and the method (ModelConfig::method)
  int64_t batch_size = 8;
  double lr = 7e-5;  // released config (the paper says 1e-4)
  LrSchedule lr_schedule = LrSchedule::constant;
  double weight_decay = 0.01;
  int64_t steps = 1000;
  int64_t log_every = 10;
  int64_t val_every = 200;
  int64_t checkpoint_every = 200;
  int64_t val_batches = 8;
  int64_t max_frames = 150;  // independent: crop longer segments to 5 s
  // Weights of the KL terms and of the latent (text-motion embedding) loss; the motion branch's
  // reconstruction weighs 1. The released values are 1e-5 each.
  double kl_weight = 1e-5, latent_weight = 1e-5;
  // Weight of the text branch's reconstruction (released: 1). Below 1 the text distribution is
  // shaped more by its KL to the motion posteriors than by decoding toward each text's mean
  // motion, which a motion's phase makes static (models/README.md).
  double text_recons_weight = 1.0;
  // Weight of a loss on the frame-to-frame differences of each decoded motion against its
  // target's, both branches (released: 0, no such term). The features' movement within a window
  // is ~6 % of their variance, so the reconstruction alone learns postures first.
  double velocity_weight = 0.0;
  // Decay of an exponential moving average of the weights (0: none, released). With d > 0,
  // validation and the model file use the average, updated after every optimizer step with
  // min(d, (1 + s) / (10 + s)) at step s: the weights of one step at a large rate are noisy.
  double ema_decay = 0.0;
  // Share of the training draws whose text is replaced by one of its paraphrases (a random
  // choice per sample and step, from the dataset's paraphrase table, meta "paraphrases"; 0:
  // the dataset's texts only). The paraphrases held out for evaluation are never in that table.
  double paraphrase_share = 0.0;
  // The canonical frame of the training motions (and so of the statistics): "heading"
  // (released) or "travel" (features/rfeats.h). Generation inverts both the same way.
  Facing facing = Facing::heading;
  // TEACH: the frame of each pair's second action, "shared" (released) or "travel" (its own
  // direction of travel; features/rfeats.h ActionFrame). The model file records it for generation.
  ActionFrame action_frame = ActionFrame::shared;
  uint64_t seed = 0;
  DeviceSpec device;  // how a run trains, not what: a checkpoint resumes on any device/precision
  Precision precision = Precision::fp32;

  // The learning rate of optimizer step `step` (0-based) under lr_schedule.
  double lr_at(int64_t step) const;

  nlohmann::json to_json() const;
  static TrainConfig from_json(const nlohmann::json& j);
  // "key=value" with dotted keys into the JSON (model.latent_dim=64, lr=1e-4, ...).
  static void apply_set(nlohmann::json& j, const std::string& assignment);
};

TrainConfig load_train_config(const std::filesystem::path& path, const std::vector<std::string>& sets = {});

}  // namespace teach::train
