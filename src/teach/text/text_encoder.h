// The language model interface TEACH's text encoder consumes: a frozen pretrained encoder that
// turns a batch of instructions into per-token features with a padding mask, plus one sentence
// embedding per text. The default is Universal Sentence Encoder Lite (use_lite.h); other
// encoders (DistilBERT from user weights, word vectors) implement the same interface.
// Outputs never require gradients and are plain CPU float32 tensors.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace teach::text {

struct TextEncoding {
  at::Tensor features;  // [B, L, dim()] float32; zeros at padding; L = max(1, longest text)
  at::Tensor mask;      // [B, L] bool, true at the real tokens
  at::Tensor sentence;  // [B, sentence_dim()] float32
};

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  virtual std::string name() const = 0;
  virtual int64_t dim() const = 0;           // width of the per-token features
  virtual int64_t sentence_dim() const = 0;  // width of the sentence embeddings
  // Encodes a batch (texts in UTF-8; "" is allowed and gives an all-false mask row).
  virtual TextEncoding encode(const std::vector<std::string>& texts) = 0;

  at::Tensor embed(const std::vector<std::string>& texts) { return encode(texts).sentence; }
};

// Wraps an encoder with a cache of each unique text's outputs: a batch only runs the texts
// that were never seen, then is assembled from the cache. Thread-safe (one lock).
class CachedTextEncoder final : public TextEncoder {
 public:
  explicit CachedTextEncoder(std::shared_ptr<TextEncoder> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  int64_t dim() const override { return inner_->dim(); }
  int64_t sentence_dim() const override { return inner_->sentence_dim(); }
  TextEncoding encode(const std::vector<std::string>& texts) override;

  size_t cached() const;
  uint64_t misses() const;  // texts the inner encoder ran
  void clear();
  TextEncoder& inner() { return *inner_; }

 private:
  struct Entry {
    at::Tensor features;  // [L_i, dim]
    at::Tensor sentence;  // [sentence_dim]
  };
  std::shared_ptr<TextEncoder> inner_;
  mutable std::mutex mu_;
  std::unordered_map<std::string, Entry> cache_;
  uint64_t misses_ = 0;
};

// The default encoder, cached: Universal Sentence Encoder Lite from `model_dir`, or when that
// is empty from $TEACH_USE_DIR or the npm cache that scripts/setup_npm.sh fills.
std::shared_ptr<TextEncoder> make_default_text_encoder(const std::filesystem::path& model_dir = {});

}  // namespace teach::text
