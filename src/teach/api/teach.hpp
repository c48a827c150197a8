// The public C++ API of libteach: TEACH text-to-motion generation on the torch-free inference
// core, the exporters, and the sentence encoder. Front ends (the teach CLI, the C API in
// teach.h, bindings) use this header; everything behind it may change.
//
//   auto model = teach::Model::load();                 // the shipped TEACH model
//   auto motion = model.generate({{"walk", 90}, {"wave hello", 60}});  // frames at 30 fps
//   teach::save(motion, "out.glb");                    // format from the extension
//
// Errors are teach::Error exceptions with a one-line message.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "teach/api/export.h"          // save, write_exports, ExportOptions, formats
#include "teach/body/motion_result.h"  // MotionResult
#include "teach/core/enums.h"          // Method, Align, Format
#include "teach/core/error.h"          // Error
#include "teach/formats/prompts.h"     // Action, actions_from_args, actions_from_file
#include "teach/text/vocabulary.h"     // PromptReport, NearText, the verdict thresholds

namespace teach {

using Action = generate::Action;
using Motion = body::MotionResult;
using formats::VocabularyEntry;
using generate::actions_from_args;
using generate::actions_from_file;
using io::ExportOptions;
using text::far_note;
using text::NearText;
using text::PromptReport;

inline constexpr int kApiVersion = 3;
const char* version();  // "0.2.0"

struct GenerateOptions {
  int64_t slerp_window = -1;  // W in frames (0 disables Slerp); -1: the model's default
  Align align = Align::full;
  bool mean = false;   // decode the mean latent instead of a sample
  uint64_t seed = 0;   // the noise stream of the sample (docs/GENERATION.md)
  int threads = 0;     // 0: TEACH_THREADS, else every hardware thread
  bool ground = true;  // foot grounding (docs/GENERATION.md): feet on the floor where they touch it
};

struct LoadOptions {
  // Folder of the text encoder the model was trained with (USE-Lite's dist/ folder); empty:
  // $TEACH_USE_DIR, else the setup cache.
  std::filesystem::path text_encoder_dir;
};

// The shipped TEACH model (models/teach/model.safetensors of the build).
std::filesystem::path default_model_path();
// The shipped model of a method.
std::filesystem::path shipped_model_path(Method method);
// The texts a model was trained on with their training pairs and seconds, most data first: the
// vocabulary the model file carries (docs/MODEL_FILE.md); empty where it carries none. Reads
// the file's header only (no text encoder).
std::vector<VocabularyEntry> model_vocabulary(const std::filesystem::path& model_file);

class Model {
 public:
  static Model load(const std::filesystem::path& path = default_model_path(), const LoadOptions& opt = {});

  Method method() const;
  double fps() const;
  int64_t past_frames() const;           // P (0 for TEMOS models)
  int64_t default_slerp_window() const;  // W
  int64_t max_action_frames() const;
  int64_t max_total_frames() const;  // of one sequence (Joint: its positional table)
  const std::filesystem::path& path() const;
  const std::vector<VocabularyEntry>& vocabulary() const;  // model_vocabulary(path())
  // For each prompt its nearest training texts and a verdict (docs/EXPLAIN.md); a one-line
  // error for an empty prompt or a model without a vocabulary.
  std::vector<PromptReport> explain(const std::vector<std::string>& prompts, int threads = 0) const;

  // One-line errors for actions this model cannot generate (empty texts, too short or long).
  void validate(const std::vector<Action>& actions, const GenerateOptions& opt = {}) const;
  // Thread-safe: one Model serves concurrent calls.
  Motion generate(const std::vector<Action>& actions, const GenerateOptions& opt = {}) const;
  // Sentence embeddings of the model's text encoder: texts x sentence_dim() floats.
  std::vector<float> encode_text(const std::vector<std::string>& texts, int threads = 0) const;
  int64_t sentence_dim() const;

  struct Impl;

 private:
  explicit Model(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

// The default sentence encoder on its own (Universal Sentence Encoder Lite).
class SentenceEncoder {
 public:
  static SentenceEncoder load(const std::filesystem::path& dir = {});
  int64_t dim() const;
  std::vector<float> encode(const std::vector<std::string>& texts, int threads = 0) const;  // texts x dim
  // The token pieces of a text and their ids.
  std::vector<std::pair<std::string, int32_t>> tokens(const std::string& text) const;

  struct Impl;

 private:
  explicit SentenceEncoder(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

// Cosine similarity of two embeddings of n floats.
double similarity(const float* a, const float* b, int64_t n);

// Writes one file in `format`, or in the format its extension names.
void save(const Motion& m, const std::filesystem::path& path, Format format, const ExportOptions& opt = {});
void save(const Motion& m, const std::filesystem::path& path, const ExportOptions& opt = {});
// A result .npz written by save / teach generate.
Motion load_motion(const std::filesystem::path& path);

// The process set-up the CLI does once: allocator tuning; returns the default thread count.
int configure_process();
// "teach 0.2.0", the kernels in use, threads: one item per line.
std::string runtime_report();

}  // namespace teach
