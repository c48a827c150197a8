#include "teach/text/vocabulary.h"

#include <algorithm>
#include <cstdio>
#include <numeric>

#include "teach/core/error.h"

namespace teach::text {

Verdict verdict_of(double similarity) {
  if (similarity >= kKnownSimilarity) return Verdict::known;
  return similarity >= kNearSimilarity ? Verdict::near : Verdict::far;
}

formats::Vocabulary embed_vocabulary(std::vector<formats::VocabularyEntry> entries, TextEncoder& enc, int threads) {
  formats::Vocabulary v;
  std::vector<std::string> texts;
  for (const auto& e : entries) texts.push_back(e.text);
  v.entries = std::move(entries);
  v.dim = enc.sentence_dim();
  v.embeddings = enc.embed(texts, threads);
  return v;
}

std::vector<PromptReport> explain_prompts(const std::vector<std::string>& prompts, const formats::Vocabulary& vocab,
                                          TextEncoder& enc, const std::string& model, int threads) {
  if (vocab.empty())
    throw Error("model " + model +
                " carries no training vocabulary (add it with: teach-train vocabulary MODEL --data DATASET)");
  if (vocab.dim != enc.sentence_dim())
    throw Error("model " + model + ": its vocabulary embeddings are " + std::to_string(vocab.dim) +
                "-d, the text encoder's " + std::to_string(enc.sentence_dim()) + "-d");
  for (size_t i = 0; i < prompts.size(); ++i)
    if (prompts[i].empty()) throw Error("prompt " + std::to_string(i + 1) + " is empty");
  const auto e = enc.embed(prompts, threads);
  const size_t d = size_t(vocab.dim), n = vocab.entries.size();
  std::vector<PromptReport> out;
  for (size_t i = 0; i < prompts.size(); ++i) {
    std::vector<double> sim(n);
    for (size_t k = 0; k < n; ++k) sim[k] = cosine_similarity(&e[i * d], &vocab.embeddings[k * d], int64_t(d));
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), size_t(0));
    const size_t top = std::min(kNearestTexts, n);
    // Ties keep the vocabulary's order (more data first).
    std::partial_sort(order.begin(), order.begin() + long(top), order.end(),
                      [&](size_t a, size_t b) { return sim[a] > sim[b] || (sim[a] == sim[b] && a < b); });
    PromptReport r;
    r.prompt = prompts[i];
    for (size_t j = 0; j < top; ++j) {
      const auto& v = vocab.entries[order[j]];
      r.nearest.push_back({v.text, sim[order[j]], v.pairs, v.seconds, v.paraphrase_of});
    }
    r.verdict = verdict_of(r.nearest.front().similarity);
    out.push_back(std::move(r));
  }
  return out;
}

nlohmann::json to_json(const PromptReport& r) {
  auto nearest = nlohmann::json::array();
  for (const auto& t : r.nearest) {
    nlohmann::json n = {{"text", t.text}, {"similarity", t.similarity}, {"pairs", t.pairs}, {"seconds", t.seconds}};
    if (!t.paraphrase_of.empty()) n["paraphrase_of"] = t.paraphrase_of;
    nearest.push_back(std::move(n));
  }
  return {{"prompt", r.prompt},
          {"verdict", std::string(to_string(r.verdict))},
          {"nearest", nearest},
          {"note", r.verdict == Verdict::far ? nlohmann::json(far_note(r)) : nlohmann::json(nullptr)}};
}

}  // namespace teach::text

namespace teach {

std::string far_note(const PromptReport& r) {
  char sim[16];
  std::snprintf(sim, sizeof sim, "%.2f", r.nearest.front().similarity);
  return "note: '" + r.prompt + "' is far from what this model was trained on; nearest: '" + r.nearest.front().text +
         "' (" + sim + ")";
}

}  // namespace teach
