// Model files with random weights for tests that need a TEACH or TEMOS network but no training:
// every parameter under its released name (docs/MODEL_PARAMETERS.md), drawn from a seeded
// normal stream and scaled by 1/sqrt(fan-in), layer norms near identity.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "teach/core/enums.h"
#include "teach/formats/model_file.h"

namespace teach::test {

// Every parameter name and shape of a model config, in a fixed order.
std::vector<std::pair<std::string, std::vector<int64_t>>> parameter_shapes(const model::ModelConfig& c);

// A small config (d 16, 2 heads, ff 32, 1 layer) of the right kind for the method.
model::ModelConfig tiny_config(Method method, int64_t text_dim);

formats::ModelMeta random_meta(const model::ModelConfig& c, Method method, const formats::TextEncoderId& text);

void write_random_model(const std::filesystem::path& path, const model::ModelConfig& c, Method method,
                        const formats::TextEncoderId& text, uint64_t seed,
                        ActionFrame action_frame = ActionFrame::shared);

}  // namespace teach::test
