// A TEACH or TEMOS network loaded from a model file for inference: the text encoder
// (TextHistEncoder) and the MotionDecoder on weights packed once; the motion encoder
// (training only) is not loaded. Immutable after construction, so one instance serves
// concurrent calls, each with its own Workspace.
#pragma once

#include <memory>

#include "teach/formats/model_file.h"
#include "teach/infer/motion_decoder.h"
#include "teach/infer/text_hist_encoder.h"

namespace teach::infer {

class TeachNet {
 public:
  // `name` (the file's path) labels errors.
  TeachNet(formats::ModelFile file, std::string name);
  const std::string& name() const { return name_; }
  const formats::ModelMeta& meta() const { return file_.meta; }
  const model::ModelConfig& config() const { return file_.meta.config; }
  const TextHistEncoder& text_encoder() const { return *text_; }
  const MotionDecoder& decoder() const { return *decoder_; }

 private:
  formats::ModelFile file_;  // the mapped tensors the layers point into
  std::string name_;
  PositionalTable pe_;
  FloatBuffer arena_;  // packed weights
  std::unique_ptr<TextHistEncoder> text_;
  std::unique_ptr<MotionDecoder> decoder_;
};

}  // namespace teach::infer
