// `teach eval`: generates one motion per evaluation pair for each model and scores it against
// the real pair with the paper's metrics (metrics.h), in the layouts of the paper's Table 1
// (methods), Table 2 (Slerp and alignment) and Table 3 (number of past frames P).
//
// Pair k (in dataset order) is generated with seed k * samples + s for its sample s, so a run
// is a pure function of the dataset, the models and the options, whatever the number of
// workers (each output of the inference kernels is summed in one order whatever the threads). Runs per model:
//   TEACH, Independent: the main setting (Slerp window W, alignment `align`), then without
//   Slerp with and without alignment (Table 2); Joint: one pass (nothing to align or Slerp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/data/dataset.h"
#include "teach/eval/metrics.h"
#include "teach/eval/plausibility.h"
#include "teach/generate/generator.h"
#include "teach/text/text_encoder.h"

namespace teach::eval {

struct EvalModel {
  std::string label;  // as given on the command line ("teach", "teach_p10", ...)
  std::filesystem::path path;
};

struct EvalOptions {
  std::string split = "val";  // val | train | all
  int64_t samples = 1;        // samples per pair
  int64_t slerp_window = 8;   // W of the main setting (0: no Slerp)
  Align align = Align::full;
  int64_t max_pairs = 0;  // 0: every pair of the split
  int jobs = 0;           // pairs generated at once; 0: one per hardware thread
  bool ground = true;     // foot grounding of the generated motion, as teach generate does
  // Text faithfulness (faithfulness.h): the most frequent training texts, samples of each,
  // frames per sample (also the length of the real reference windows). 0 labels: skipped.
  int64_t faith_labels = 20, faith_samples = 5, faith_frames = 60;
};

// One (model, setting) evaluated over all pairs.
struct RunResult {
  std::string label, method;
  int64_t hist_frames = 0;   // P (TEACH only)
  int64_t slerp_window = 0;  // W used
  std::string align;         // full | translation | none | n/a (joint)
  bool main = false;         // the setting of Table 1
  int64_t sequences = 0, frames = 0;
  ApeAve ape_ave;
  double transition = 0;          // mean transition distance (m)
  double peak_jerk = 0, auj = 0;  // metres / frame^3
  int64_t jerk_windows = 0;
  Plausibility plausibility;  // over the generated pairs
};

// One text's samples in the faithfulness test, against the windows of every clip.
struct FaithfulText {
  std::string text;
  int64_t correct = 0;
  bool heldout = false;                      // the text has held-out windows
  int64_t correct_heldout = 0;               // of its samples, against the held-out windows only
  std::map<std::string, int64_t> taken_for;  // the nearest window's text: how many samples
  double amplitude = 0;                      // mean motion_amplitude of the samples (m)
};

// Text faithfulness of one model: top-1 nearest neighbour among real windows.
struct FaithfulnessResult {
  std::string label, method;
  int64_t samples = 0, correct_all = 0;              // reference: windows of every clip with those texts
  int64_t heldout_samples = 0, correct_heldout = 0;  // texts with held-out windows; reference: held-out windows only
  std::vector<FaithfulText> per_text;                // in the order of EvalReport::faith_texts
  double se_all = 0, se_heldout = 0;                 // standard_error_over_texts of the two top-1 rates
};

struct EvalReport {
  std::string dataset, split;
  int64_t pairs = 0, samples = 1;
  bool ground = true;                          // the generated motion was grounded
  double gt_transition = 0, gt_peak_jerk = 0;  // of the real pairs
  std::vector<RunResult> runs;
  Plausibility gt_plausibility;                  // of the real pairs
  std::vector<std::string> faith_texts;          // the texts of the faithfulness test, most frequent first
  std::vector<std::string> faith_heldout_texts;  // those with held-out windows
  std::vector<double> real_amplitude;            // per faith text: mean motion_amplitude of its real windows
  int64_t faith_samples = 0, faith_frames = 0, real_heldout_windows = 0, real_heldout_correct = 0;
  // The held-out column's ceiling for a model that reproduces its training windows exactly: per
  // held-out text (faith_heldout_texts order), the share of its training windows whose nearest
  // held-out window carries it; their mean and standard error over the texts, as a model's.
  std::vector<double> real_train_vs_heldout_per_text;
  double real_train_vs_heldout = 0, real_train_vs_heldout_se = 0;
  std::vector<FaithfulnessResult> faithfulness;
  double seconds = 0;

  nlohmann::json to_json() const;
  // Table 1, Table 2, Table 3 (when TEACH models with different P were given) and the jerk table.
  std::string markdown() const;
};

// The pairs of a split with both actions at least `min_frames` long, in dataset order.
std::vector<data::DatasetPair> eval_pairs(const data::Dataset& ds, const std::string& split, int64_t min_frames);

// Joints (Y up, metres) of frames [begin, end) of a dataset clip.
JointSeq clip_joints(const data::Dataset& ds, int32_t clip, int64_t begin, int64_t end);
// Joints (Y up) of a generated motion.
JointSeq result_joints(const body::MotionResult& m);

EvalReport evaluate(const data::Dataset& ds, const std::string& dataset_name, const std::vector<EvalModel>& models,
                    const std::shared_ptr<text::TextEncoder>& text, const EvalOptions& opt);

}  // namespace teach::eval
