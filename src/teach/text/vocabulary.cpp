#include "teach/text/vocabulary.h"

#include <algorithm>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/core/text_rule.h"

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
                                          TextEncoder& enc, const std::string& model, int threads,
                                          const std::vector<std::string>& common_actions) {
  if (vocab.empty())
    throw Error("model " + model +
                " carries no training vocabulary (add it with: teach-train vocabulary MODEL --data DATASET)");
  if (vocab.dim != enc.sentence_dim())
    throw Error("model " + model + ": its vocabulary embeddings are " + std::to_string(vocab.dim) +
                "-d, the text encoder's " + std::to_string(enc.sentence_dim()) + "-d");
  std::vector<std::string> texts;
  for (size_t i = 0; i < prompts.size(); ++i) {
    if (prompts[i].empty()) throw Error("prompt " + std::to_string(i + 1) + " is empty");
    texts.push_back(checked_text(prompts[i], "prompt " + std::to_string(i + 1)));
  }
  const auto e = enc.embed(texts, threads);
  const size_t d = size_t(vocab.dim), n = vocab.entries.size();
  auto nearest_training = [&](const float* x) {
    double best = -1;
    for (size_t k = 0; k < n; ++k) best = std::max(best, cosine_similarity(x, &vocab.embeddings[k * d], int64_t(d)));
    return best;
  };
  // The common actions no training text is a paraphrase of: what the data has no recordings of
  // ("stand up" is 0.71 to "stand", "kneel down" 0.77 to "knee raises": related, not recorded).
  const auto c = enc.embed(common_actions, threads);
  std::vector<size_t> missing;
  for (size_t a = 0; a < common_actions.size(); ++a)
    if (nearest_training(&c[a * d]) < kAbsentMatchSimilarity) missing.push_back(a);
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
    r.prompt = texts[i];
    for (size_t j = 0; j < top; ++j) {
      const auto& v = vocab.entries[order[j]];
      r.nearest.push_back({v.text, sim[order[j]], v.pairs, v.seconds, v.paraphrase_of});
    }
    r.verdict = verdict_of(r.nearest.front().similarity);
    // Absent: the prompt's most similar common action is one the data lacks, and the prompt is
    // closer to it than to any training text.
    double best = -1;
    size_t best_a = 0;
    for (size_t a = 0; a < common_actions.size(); ++a) {
      const double s = cosine_similarity(&e[i * d], &c[a * d], int64_t(d));
      if (s > best) best = s, best_a = a;
    }
    if (!common_actions.empty() && best >= kAbsentMatchSimilarity && best > r.nearest.front().similarity &&
        std::find(missing.begin(), missing.end(), best_a) != missing.end()) {
      r.absent = common_actions[best_a];
      r.verdict = Verdict::far;
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<std::string> load_common_actions(const std::filesystem::path& path) {
  std::vector<std::string> out;
  std::istringstream in(read_input(path, InputKind::label_table));
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty() && line[0] != '#') out.push_back(line);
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
          {"absent", r.absent.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.absent)},
          {"note", r.verdict == Verdict::far ? nlohmann::json(far_note(r)) : nlohmann::json(nullptr)}};
}

}  // namespace teach::text

namespace teach {

std::string far_note(const PromptReport& r) {
  char sim[16];
  std::snprintf(sim, sizeof sim, "%.2f", r.nearest.front().similarity);
  if (!r.absent.empty())
    return "note: this model's training data has no recordings of '" + r.absent + "' (asked by '" + r.prompt +
           "'); nearest training text: '" + r.nearest.front().text + "' (" + sim + ")";
  return "note: '" + r.prompt + "' is far from what this model was trained on; nearest: '" + r.nearest.front().text +
         "' (" + sim + ")";
}

}  // namespace teach
