// The training vocabulary of a prepared dataset: what a model trained on it knows (model files
// carry it, teach/formats/model_vocabulary.h; the model card's table is the same numbers).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/data/dataset.h"
#include "teach/formats/model_vocabulary.h"
#include "teach/text/paraphrases.h"

namespace teach::data {

// Every text of a training pair (clips outside the validation split), with its training pairs
// (a pair counts once per distinct text) and the seconds of its training segments; most seconds
// first, then by text. Texts of training clips without a pair are left out: TEACH and Joint never
// see them.
std::vector<formats::VocabularyEntry> training_vocabulary(const Dataset& ds);

// {label: [train paraphrases]} for the labels with training pairs in `ds` (the meta key
// "paraphrases" the trainer reads).
nlohmann::json training_paraphrases(const text::ParaphraseTable& table, const data::Dataset& ds);

// The table of a dataset's meta "paraphrases" (empty when it has none); `where` labels errors.
std::map<std::string, std::vector<std::string>> dataset_paraphrases(const data::Dataset& ds, const std::string& where);

}  // namespace teach::data
