// forward_seq (DEFINITIONS §6) on the LibTorch modules: the normalized features of each action, the
// way the inference core computes them (teach/generate/generator.h), for the equality suite
// and the benchmarks' LibTorch column. Eval mode, no gradients.
#pragma once

#include <vector>

#include "teach/core/enums.h"
#include "teach/formats/model_file.h"
#include "teach/generate/generator.h"
#include "teach/text/text_encoder.h"
#include "teach_train/model/teach_model.h"

namespace teach::model {

// features [frames_i, nfeats] float32 per action (one tensor for Joint); the W placeholder
// frames before an action are zeros, as in the core. `noise` gives the eps of each draw. With
// the model file's `meta`, a TEACH model of action_frame travel turns each later action's past
// and frames as the core does (DEFINITIONS §6, with the losses' turn_normalized_features).
std::vector<at::Tensor> forward_seq(TeachModel& m, text::TextEncoder& text, const std::vector<teach::Action>& actions,
                                    int64_t slerp_window, bool mean, const generate::NoiseFn& noise,
                                    const formats::ModelMeta* meta = nullptr);

}  // namespace teach::model
