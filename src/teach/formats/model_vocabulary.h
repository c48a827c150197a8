// The training vocabulary a model file carries (docs/MODEL_FILE.md): every text of its training
// split with the number of training pairs and seconds of training motion (the model card's
// table), in the metadata key `vocabulary`, and the texts' sentence embeddings under the model's
// text encoder in the tensor `vocabulary.sentence_embeddings` [texts, sentence dim], so that a
// model can say which prompts it knows (teach explain) without its dataset.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teach/formats/safetensors.h"
#include "teach/teach.hpp"

namespace teach::formats {

inline constexpr const char* kVocabularyTensor = "vocabulary.sentence_embeddings";

using VocabularyEntry = teach::VocabularyEntry;  // the public API's (teach/teach.hpp)

struct Vocabulary {
  std::vector<VocabularyEntry> entries;  // most training seconds first
  std::vector<float> embeddings;         // entries x dim, row-major
  int64_t dim = 0;                       // width of the sentence embeddings
  bool empty() const { return entries.empty(); }
};

// The `vocabulary` metadata value: [{"text", "pairs", "seconds"[, "paraphrase_of"]}, ...].
std::string vocabulary_json(const std::vector<VocabularyEntry>& entries);
std::vector<VocabularyEntry> parse_vocabulary(const std::string& json, const std::string& where);
// The embeddings tensor of a file whose metadata lists `v.entries`; checks its shape and values.
void read_vocabulary_embeddings(const SafeTensors& st, Vocabulary& v, const std::string& where);
// Checks a vocabulary before it is written (sizes, finite values, unique non-empty texts).
void check_vocabulary(const Vocabulary& v, const std::string& where);

}  // namespace teach::formats
