#include "teach/data/vocabulary.h"

#include <algorithm>
#include <map>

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

}  // namespace teach::data
