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
// A prompt asks for a common action when it is a paraphrase of it ("throw the ball" / "throw a
// ball" 0.90, "climb up the stairs" / "climb stairs" 0.87 under USE-Lite), not merely related:
// "walk forward" / "walk backwards" is 0.75.
inline constexpr double kAbsentMatchSimilarity = 0.80;

using teach::NearText;  // the public API's report types (teach/teach.hpp)
using teach::PromptReport;

Verdict verdict_of(double similarity);

// The sentence embeddings of `texts` with `enc`, for a model file's vocabulary.
formats::Vocabulary embed_vocabulary(std::vector<formats::VocabularyEntry> entries, TextEncoder& enc, int threads = 1);
// One report per prompt against `vocab` (whose embeddings must come from `enc`'s family: same
// width). Empty prompts and a model without a vocabulary are one-line errors naming `model`.
// `common_actions`: actions users often ask for; a prompt whose most similar one is at least
// kAbsentMatchSimilarity to it and closer than any training text, and one no training text is
// that similar to, is reported absent: the data has no recordings of it.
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
