// teach-train vocabulary: gives a model file the training vocabulary of the dataset it was
// trained on (teach/formats/model_vocabulary.h) without retraining: every tensor and metadata
// value is copied unchanged, the vocabulary (texts, training pairs, seconds) is computed from
// the dataset's training split and embedded with the model's text encoder. How the shipped
// models got theirs (models/README.md).
#pragma once

#include <filesystem>

#include "teach/data/dataset.h"
#include "teach/text/text_encoder.h"

namespace teach::train {

void add_vocabulary(const std::filesystem::path& model_in, const std::filesystem::path& out, const data::Dataset& ds,
                    text::TextEncoder& enc);

}  // namespace teach::train
