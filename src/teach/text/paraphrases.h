// The paraphrase table (data/labels/paraphrases.tsv): for each action label, other ways users
// say it ("wave the right hand" / "waving with the right hand"; "stand" / "stand still"). Rows
// marked `train` augment the texts at training time (TrainConfig::paraphrase_share) and make a
// prompt "known" to teach explain; rows marked `heldout` are never trained on, so that
// `teach eval --behaviour` can test how a model takes words it has not seen.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace teach::text {

enum class ParaphraseUse { train, heldout };

struct ParaphraseTable {
  std::map<std::string, std::vector<std::string>> train, heldout;  // label -> paraphrases
};

// TSV with columns label, paraphrase, use (train | heldout). A row whose label has the words
// "left" or "right" also gives its mirror (text/mirror_text.h) unless the table has that label's
// own rows. Refuses a paraphrase that is both train and held out, or is itself a label.
ParaphraseTable load_paraphrases(const std::filesystem::path& path);

}  // namespace teach::text
