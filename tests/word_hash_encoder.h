// A small deterministic text encoder for fast tests of the trainer and the generator: one
// token per word, each a pseudo-random vector seeded by the word's hash (the real encoder,
// Universal Sentence Encoder Lite, is tested in tests/text).
#pragma once

#include <torch/torch.h>

#include <functional>
#include <sstream>

#include "teach/text/text_encoder.h"

namespace teach::test {

class WordHashEncoder final : public text::TextEncoder {
 public:
  std::string name() const override { return "word-hash"; }
  int64_t dim() const override { return 8; }
  int64_t sentence_dim() const override { return 8; }
  text::TextEncoding encode(const std::vector<std::string>& texts) override {
    std::vector<std::vector<std::string>> words;
    int64_t L = 1;
    for (const auto& t : texts) {
      std::vector<std::string> w;
      std::stringstream ss(t);
      for (std::string x; ss >> x;) w.push_back(x);
      L = std::max<int64_t>(L, int64_t(w.size()));
      words.push_back(w);
    }
    const int64_t B = int64_t(texts.size());
    auto f = torch::zeros({B, L, 8});
    auto m = torch::zeros({B, L}, torch::kBool);
    for (int64_t b = 0; b < B; ++b)
      for (size_t i = 0; i < words[b].size(); ++i) {
        auto gen = at::make_generator<at::CPUGeneratorImpl>(std::hash<std::string>{}(words[b][i]));
        f[b][int64_t(i)] = torch::randn({8}, gen);
        m[b][int64_t(i)] = true;
      }
    return {f, m, f.sum(1)};
  }
};

}  // namespace teach::test
