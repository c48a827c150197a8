// What a model knows about a prompt: the training texts nearest to it under the model's text
// encoder (cosine similarity of sentence embeddings) and a verdict, known / near / far, from
// the thresholds below (measured in docs/EXPLAIN.md). teach explain, the note of teach generate,
// the C API and the Python module all report through this file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/core/enums.h"
#include "teach/formats/model_vocabulary.h"
#include "teach/text/text_encoder.h"

namespace teach::text {

// known: the training text itself (surface variants such as "Walk" or "walk." already score
// 0.57-0.95 with USE-Lite, so they are other texts to the model). near: as close as a typical
// paraphrase of a training text (median 0.71) and above every out-of-vocabulary motion and
// unrelated sentence measured (at most 0.69). far: below that.
using teach::kKnownSimilarity;  // the public API's thresholds (teach/teach.hpp)
using teach::kNearSimilarity;
inline constexpr size_t kNearestTexts = 5;

using teach::NearText;  // the public API's report types (teach/teach.hpp)
using teach::PromptReport;

Verdict verdict_of(double similarity);

// The sentence embeddings of `texts` with `enc`, for a model file's vocabulary.
formats::Vocabulary embed_vocabulary(std::vector<formats::VocabularyEntry> entries, TextEncoder& enc, int threads = 1);
// One report per prompt against `vocab` (whose embeddings must come from `enc`'s family: same
// width). Empty prompts and a model without a vocabulary are one-line errors naming `model`.
// `common_actions`: actions users often ask for; a prompt at least near one of them (the most
// similar) that no training text is near is reported absent: the data has no recordings of it.
std::vector<PromptReport> explain_prompts(const std::vector<std::string>& prompts, const formats::Vocabulary& vocab,
                                          TextEncoder& enc, const std::string& model, int threads = 1,
                                          const std::vector<std::string>& common_actions = {});
// The common actions of a text file: one per line, '#' comments and blank lines skipped.
std::vector<std::string> load_common_actions(const std::filesystem::path& path);

// teach::far_note (teach/teach.hpp) is defined with these, in vocabulary.cpp.
// {"prompt", "verdict", "nearest": [{"text", "similarity", "pairs", "seconds"}], "note": far_note
// or null}: teach explain --json and the Python module's dicts.
nlohmann::json to_json(const PromptReport& r);

}  // namespace teach::text
