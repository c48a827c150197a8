#include "teach/text/text_encoder.h"

#include <cmath>

#if !TEACH_TEXT_NO_ICU
#include "teach/text/distilbert.h"
#endif
#include "teach/text/use_lite.h"

namespace teach::text {

std::vector<float> TextEncoder::embed(const std::vector<std::string>& texts, int threads) {
  std::vector<float> out;
  out.reserve(texts.size() * size_t(sentence_dim()));
  for (const auto& t : texts) {
    const auto f = encode(t, threads);
    out.insert(out.end(), f->sentence.begin(), f->sentence.end());
  }
  return out;
}

std::shared_ptr<const TextFeatures> CachedTextEncoder::encode(const std::string& text, int threads) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = cache_.find(text); it != cache_.end()) return it->second;
  }
  auto f = inner_->encode(text, threads);  // outside the lock: other texts go on meanwhile
  std::lock_guard<std::mutex> lock(mu_);
  auto [it, inserted] = cache_.emplace(text, std::move(f));
  if (inserted) ++misses_;
  return it->second;
}

size_t CachedTextEncoder::cached() const {
  std::lock_guard<std::mutex> lock(mu_);
  return cache_.size();
}

uint64_t CachedTextEncoder::misses() const {
  std::lock_guard<std::mutex> lock(mu_);
  return misses_;
}

void CachedTextEncoder::clear() {
  std::lock_guard<std::mutex> lock(mu_);
  cache_.clear();
}

std::shared_ptr<TextEncoder> make_default_text_encoder(const std::filesystem::path& model_dir) {
#if !TEACH_TEXT_NO_ICU  // DistilBERT's WordPiece needs ICU, which the WebAssembly build has not
  if (DistilBertEncoder::is_distilbert_dir(model_dir))
    return std::make_shared<CachedTextEncoder>(std::make_shared<DistilBertEncoder>(model_dir));
#endif
  return std::make_shared<CachedTextEncoder>(std::make_shared<UseLiteEncoder>(model_dir));
}

double cosine_similarity(const float* a, const float* b, int64_t n) {
  double ab = 0, aa = 0, bb = 0;
  for (int64_t i = 0; i < n; ++i) ab += double(a[i]) * b[i], aa += double(a[i]) * a[i], bb += double(b[i]) * b[i];
  return ab / std::max(std::sqrt(aa * bb), 1e-24);
}

}  // namespace teach::text
