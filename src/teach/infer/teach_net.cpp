#include "teach/infer/teach_net.h"

namespace teach::infer {

TeachNet::TeachNet(formats::ModelFile file, std::string name)
    : file_(std::move(file)), name_(std::move(name)), pe_(file_.meta.config.latent_dim) {
  WeightPacker w(file_.tensors);
  text_ = std::make_unique<TextHistEncoder>(file_.meta.config, w, pe_);
  decoder_ = std::make_unique<MotionDecoder>(file_.meta.config, w, pe_);
  arena_ = w.pack();
}

}  // namespace teach::infer
