#include "teach/text/paraphrases.h"

#include <algorithm>
#include <set>
#include <sstream>

#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/text/mirror_text.h"

namespace teach::text {

ParaphraseTable load_paraphrases(const std::filesystem::path& path) {
  std::istringstream in(read_input(path, InputKind::label_table));
  ParaphraseTable t;
  std::string line;
  int lineno = 0;
  bool header = false;
  auto fail = [&](const std::string& why) {
    throw Error("paraphrases: " + path.string() + ":" + std::to_string(lineno) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, '\t');) cols.push_back(c);
    if (!header) {
      if (cols != std::vector<std::string>{"label", "paraphrase", "use"})
        fail("the header must be: label, paraphrase, use (tab-separated)");
      header = true;
      continue;
    }
    if (cols.size() != 3 || cols[0].empty() || cols[1].empty()) fail("expected a label, a paraphrase and a use");
    if (cols[2] != "train" && cols[2] != "heldout")
      fail("use must be train or heldout, got '" + printable(cols[2]) + "'");
    auto& side = cols[2] == "train" ? t.train : t.heldout;
    auto& v = side[cols[0]];
    if (std::find(v.begin(), v.end(), cols[1]) == v.end()) v.push_back(cols[1]);
  }
  if (!header) throw Error("paraphrases: " + path.string() + ": empty file");
  // Mirrors of side-worded labels the table does not give itself.
  for (auto* side : {&t.train, &t.heldout}) {
    std::map<std::string, std::vector<std::string>> add;
    for (const auto& [label, v] : *side) {
      if (!has_side_words(label)) continue;
      const std::string m = mirror_text(label);
      if (t.train.count(m) || t.heldout.count(m)) continue;
      for (const auto& p : v) add[m].push_back(mirror_text(p));
    }
    side->insert(add.begin(), add.end());
  }
  std::set<std::string> labels, train;
  for (const auto* side : {&t.train, &t.heldout})
    for (const auto& [label, v] : *side) labels.insert(label);
  for (const auto& [label, v] : t.train) train.insert(v.begin(), v.end());
  for (const auto& [label, v] : t.heldout)
    for (const auto& p : v)
      if (train.count(p))
        throw Error("paraphrases: " + path.string() + ": '" + printable(p) +
                    "' is both a training and a held-out paraphrase");
  for (const auto* side : {&t.train, &t.heldout})
    for (const auto& [label, v] : *side)
      for (const auto& p : v)
        if (labels.count(p))
          throw Error("paraphrases: " + path.string() + ": '" + printable(p) + "' is itself a label");
  return t;
}

}  // namespace teach::text
