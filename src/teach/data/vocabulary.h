// The training vocabulary of a prepared dataset: what a model trained on it knows (model files
// carry it, teach/formats/model_vocabulary.h; the model card's table is the same numbers).
#pragma once

#include <vector>

#include "teach/data/dataset.h"
#include "teach/formats/model_vocabulary.h"

namespace teach::data {

// Every text of a training pair (clips outside the validation split), with its training pairs
// (a pair counts once per distinct text) and the seconds of its training segments; most seconds
// first, then by text. Texts of training clips without a pair are left out: TEACH and Joint never
// see them.
std::vector<formats::VocabularyEntry> training_vocabulary(const Dataset& ds);

}  // namespace teach::data
