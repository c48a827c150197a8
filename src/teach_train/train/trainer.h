// Training TEACH and its baselines (DEFINITIONS §5): `teach train`.
//
// Methods: "teach" (past-conditioned, trained on pairs with two decoder passes), "independent"
// (TEMOS on single segments, random 5 s crops) and "joint" (TEMOS on whole pairs with the two
// texts joined by ", "). Batches are drawn from a seeded permutation per epoch (or, where the
// dataset weighs its pairs, by weighted draws seeded per step), so a run is a
// pure function of (config, seed, dataset), the noise of each sample a function of (seed,
// step, its place in the batch); checkpoints carry the model, the optimizer, every rank's
// torch generators and the step, so --resume continues exactly where a killed run stood.
//
// With a ProcessGroup, each rank trains on its slice of every batch, gradients are averaged
// over the ranks, and the logged losses are those of the whole batch: N ranks x batch B/N
// follow the curve of one rank x batch B (dropout masks aside). Only rank 0 writes files.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <torch/optim/adamw.h>
#include "teach/data/dataset.h"
#include "teach/features/normalization.h"
#include "teach/formats/model_vocabulary.h"
#include "teach/formats/train_config.h"

#include <map>

#include "teach/text/text_encoder.h"
#include "teach_train/model/losses.h"
#include "teach_train/model/teach_model.h"
#include "teach_train/train/batch_prefetch.h"
#include "teach_train/train/distributed.h"
#include "teach_train/train/gradient_buckets.h"

namespace teach::train {

// The training samples of a dataset for a method: texts and where the motion lies. Features
// are made when a sample's batch is (on the loader thread), so that a large corpus is never
// held as tensors. Pairs need an action 0 longer than P for TEACH.
struct Sample {
  std::string text_0, text_1;  // a pair's two actions (TEACH, Joint); Independent: text_0 only
  int64_t pair = -1;           // in Dataset::pairs (teach, joint)
  int32_t clip = 0;            // the clip and frames of the pair, or of the segment (independent:
  int64_t begin = 0, end = 0;  // cropped when drawn)
};
std::vector<Sample> make_samples(const data::Dataset& ds, const TrainConfig& cfg, bool val);
// A pair sample's normalized features [T, 135] (TEACH: action 0's frames, then action 1's, in
// its own frame with ActionFrame::travel, turned by turn_1 radians from action 0's).
struct SampleFeatures {
  at::Tensor feats;
  double turn_1 = 0;
};
SampleFeatures pair_sample_features(const data::Dataset& ds, const Sample& s, const TrainConfig& cfg,
                                    const features::Normalizer& norm);
// The statistics training normalizes with (and writes into the model file): the dataset's,
// or for another canonical frame (TrainConfig::facing) the training pairs' in that frame.
features::Normalizer training_normalizer(const data::Dataset& ds, const TrainConfig& cfg);

struct StepLog {
  int64_t step = 0;
  std::map<std::string, double> losses;
  double lr = 0;  // the learning rate of this step (TrainConfig::lr_schedule)
};

class Trainer {
 public:
  // Trains on cfg.device; `group`: one of several data-parallel ranks. Both `ds` (read batch
  // by batch) and `group` must outlive the trainer.
  Trainer(TrainConfig cfg, const data::Dataset& ds, std::shared_ptr<text::TextEncoder> text,
          std::filesystem::path out_dir, ProcessGroup* group = nullptr);
  // Trains to cfg.steps; with `resume`, from out_dir/checkpoint.pt. Writes out_dir/metrics.jsonl,
  // out_dir/checkpoint.pt (atomically) and out_dir/model.safetensors at the end (with the
  // training vocabulary, embedded by the trainer's text encoder). `progress`: the model's size
  // and a progress bar on stderr.
  void run(bool resume, bool progress = true);

  // One optimizer step on the batch of `step`; returns the loss terms.
  StepLog train_step(int64_t step);
  // Validation losses of the weights the model file gets (the moving average, if any).
  std::map<std::string, double> validate();

  model::TeachModel& model() { return model_; }
  // The texts the batch of `step` says (each sample's, and TEACH's second action's after it),
  // paraphrases drawn in: what the text encoder sees in that step.
  std::vector<std::string> batch_texts(int64_t step) const;
  // The vocabulary the model file gets (texts with training pairs, then their paraphrases).
  const std::vector<formats::VocabularyEntry>& vocabulary() const { return vocabulary_; }
  // The moving average of the parameters (TrainConfig::ema_decay), in model_->parameters()
  // order; empty when ema_decay is 0.
  const std::vector<at::Tensor>& ema() const { return ema_; }
  const TrainConfig& config() const { return cfg_; }
  int64_t step() const { return step_; }

  void save_checkpoint(const std::filesystem::path& path) const;
  void load_checkpoint(const std::filesystem::path& path);

 private:
  model::LossWeights loss_weights() const {
    return {1.0, cfg_.kl_weight, cfg_.latent_weight, cfg_.text_recons_weight, cfg_.velocity_weight};
  }
  // Samples `idx` of `pool`; `first`: the place of idx[0] in the whole batch (crops are drawn per sample).
  model::PairBatch make_batch(const std::vector<size_t>& idx, const std::vector<Sample>& pool, uint64_t crop_seed,
                              int64_t first);
  std::vector<size_t> batch_indices(int64_t step) const;
  // A sample's two texts, each replaced by a training paraphrase with paraphrase_share's chance
  // when `augment` (a function of crop_seed and the sample's place in the whole batch).
  // A pair trained as two actions, the second conditioned on the first's past (TEACH); Joint
  // trains a pair as one action, Independent trains single segments.
  bool two_actions() const { return cfg_.model.traits().trains_on_pairs && !cfg_.model.traits().one_pass; }
  std::pair<std::string, std::string> sample_texts(const Sample& s, uint64_t crop_seed, int64_t place,
                                                   bool augment) const;
  model::PairBatch rank_batch(int64_t step);  // this rank's slice of the batch of `step`, on the device
  bool writer() const { return rank_ == 0; }
  uint64_t rank_seed() const;  // of the dropout generator: cfg.seed on rank 0
  // Validation losses of the parameters now in the model.
  std::map<std::string, double> validate_current();
  void update_ema(int64_t step);
  // Runs f with the moving average in place of the parameters (the parameters themselves
  // without one), then puts the parameters back.
  void with_ema_weights(const std::function<void()>& f);

  TrainConfig cfg_;
  const data::Dataset& ds_;
  std::vector<Sample> train_, val_;
  std::vector<formats::VocabularyEntry> vocabulary_;  // of the training split, for the model file
  std::vector<double> cum_weight_;  // running sum of the training samples' pair weights; empty: uniform
  std::map<std::string, std::vector<std::string>> paraphrases_;  // label -> training paraphrases
  std::shared_ptr<text::TextEncoder> text_;
  std::filesystem::path out_;
  features::Normalizer norm_;
  double fps_ = 30;
  ProcessGroup* group_ = nullptr;
  c10::Device device_;
  int rank_ = 0, world_ = 1;
  model::TeachModel model_{nullptr};
  std::unique_ptr<torch::optim::AdamW> opt_;
  std::vector<at::Tensor> ema_;
  std::unique_ptr<GradientBuckets> buckets_;
  BatchPrefetch prefetch_;
  int64_t step_ = 0;
};

}  // namespace teach::train
