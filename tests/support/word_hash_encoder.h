// A small deterministic text encoder for fast tests of the trainer and the generator: one
// token per word, each a pseudo-random vector seeded by the word's hash (the real encoder,
// Universal Sentence Encoder Lite, is tested in tests/text).
#pragma once

#include <sstream>

#include "teach/core/random.h"
#include "teach/data/dataset.h"
#include "teach/text/text_encoder.h"

namespace teach::test {

class WordHashEncoder final : public text::TextEncoder {
 public:
  static constexpr int64_t kDim = 8;
  formats::TextEncoderId id() const override { return {"word-hash", "", kDim}; }
  int64_t dim() const override { return kDim; }
  int64_t sentence_dim() const override { return kDim; }
  std::shared_ptr<const text::TextFeatures> encode(const std::string& text, int = 1) override {
    auto f = std::make_shared<text::TextFeatures>();
    std::stringstream ss(text);
    f->sentence.assign(kDim, 0.0f);
    for (std::string w; ss >> w;) {
      NormalStream noise(data::fnv1a64(w.data(), w.size()));
      for (int64_t i = 0; i < kDim; ++i) {
        const float v = noise.next();
        f->tokens.push_back(v);
        f->sentence[size_t(i)] += v;
      }
      ++f->length;
    }
    return f;
  }
};

}  // namespace teach::test
