// The language model interface TEACH's text encoder consumes: a frozen pretrained encoder that
// turns an instruction into per-token features plus one sentence embedding. The default is
// Universal Sentence Encoder Lite (use_lite.h); DistilBERT (distilbert.h), the encoder of the
// authors' released model, implements the same interface.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "teach/formats/model_file.h"  // TextEncoderId

namespace teach::text {

struct TextFeatures {
  int64_t length = 0;           // tokens (0 for an empty text)
  std::vector<float> tokens;    // [length, dim]
  std::vector<float> sentence;  // [sentence_dim]
};

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  virtual formats::TextEncoderId id() const = 0;
  virtual int64_t dim() const = 0;           // width of the per-token features
  virtual int64_t sentence_dim() const = 0;  // width of the sentence embeddings
  // One text (UTF-8; "" gives USE-Lite no tokens, DistilBERT [CLS] [SEP]). Thread-safe;
  // `threads` bounds the threads it uses.
  virtual std::shared_ptr<const TextFeatures> encode(const std::string& text, int threads = 1) = 0;

  // Sentence embeddings [texts, sentence_dim], row-major.
  std::vector<float> embed(const std::vector<std::string>& texts, int threads = 1);
};

// Wraps an encoder with a cache of each unique text's outputs. Thread-safe; concurrent misses
// of the same text may both compute it (the results are identical).
class CachedTextEncoder final : public TextEncoder {
 public:
  explicit CachedTextEncoder(std::shared_ptr<TextEncoder> inner) : inner_(std::move(inner)) {}
  formats::TextEncoderId id() const override { return inner_->id(); }
  int64_t dim() const override { return inner_->dim(); }
  int64_t sentence_dim() const override { return inner_->sentence_dim(); }
  std::shared_ptr<const TextFeatures> encode(const std::string& text, int threads = 1) override;

  size_t cached() const;
  uint64_t misses() const;  // texts the inner encoder ran
  void clear();
  TextEncoder& inner() { return *inner_; }

 private:
  std::shared_ptr<TextEncoder> inner_;
  mutable std::mutex mu_;
  std::unordered_map<std::string, std::shared_ptr<const TextFeatures>> cache_;
  uint64_t misses_ = 0;
};

// The text encoder in `model_dir`, cached: DistilBERT when the folder holds a config.json
// (the model hub's layout), else Universal Sentence Encoder Lite, from the library's data folder
// (teach::data_dir() / "use_lite") when `model_dir` is empty.
std::shared_ptr<TextEncoder> make_default_text_encoder(const std::filesystem::path& model_dir = {});

// Cosine similarity of two embeddings of n floats.
double cosine_similarity(const float* a, const float* b, int64_t n);

}  // namespace teach::text
