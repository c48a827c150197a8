#include "teach/data/vocabulary.h"

#include <algorithm>
#include <map>
#include <set>

#include "teach/core/error.h"

namespace teach::data {

std::vector<formats::VocabularyEntry> training_vocabulary(const Dataset& ds) {
  std::map<std::string, formats::VocabularyEntry> by_text;
  for (const auto& p : ds.pairs) {
    if (ds.clips[size_t(p.clip)].val) continue;
    for (const auto* t : {&p.text_a, &p.text_b}) {
      if (t == &p.text_b && p.text_b == p.text_a) break;
      auto& e = by_text[*t];
      e.text = *t;
      ++e.pairs;
    }
  }
  for (const auto& s : ds.segments)
    if (!ds.clips[size_t(s.clip)].val)
      if (auto it = by_text.find(s.text); it != by_text.end()) it->second.seconds += double(s.end - s.begin) / ds.fps;
  std::vector<formats::VocabularyEntry> out;
  for (auto& [text, e] : by_text) out.push_back(std::move(e));
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.seconds > b.seconds; });
  return out;
}

nlohmann::json training_paraphrases(const text::ParaphraseTable& table, const data::Dataset& ds) {
  std::set<std::string> trained;
  for (const auto& p : ds.pairs)
    if (!ds.clips[size_t(p.clip)].val) trained.insert({p.text_a, p.text_b});
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [label, v] : table.train)
    if (trained.count(label)) out[label] = v;
  return out;
}

std::map<std::string, std::vector<std::string>> dataset_paraphrases(const data::Dataset& ds, const std::string& where) {
  std::map<std::string, std::vector<std::string>> out;
  if (!ds.meta.is_object() || !ds.meta.contains("paraphrases")) return out;
  const auto& j = ds.meta["paraphrases"];
  if (!j.is_object()) throw Error(where + ": meta 'paraphrases' must be an object of label -> [texts]");
  for (const auto& [label, v] : j.items()) {
    if (!v.is_array()) throw Error(where + ": meta 'paraphrases' of '" + printable(label) + "' must be a list");
    for (const auto& p : v) {
      if (!p.is_string() || p.get<std::string>().empty())
        throw Error(where + ": meta 'paraphrases' of '" + printable(label) + "' must hold non-empty texts");
      out[label].push_back(p.get<std::string>());
    }
  }
  return out;
}

}  // namespace teach::data
