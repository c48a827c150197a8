// The one device a training run uses, chosen once from its config (DeviceSpec), and the
// precision it computes in there.
#pragma once

#include <c10/core/Device.h>

#include <memory>

#include "teach/formats/train_config.h"

namespace teach::train {

// The torch device of `spec`; a one-line error where this LibTorch or machine has no such
// device, or where `precision` is not offered on it (bf16 is CUDA only). A bare "cuda" is
// the GPU of this rank on its machine (LOCAL_RANK).
c10::Device resolve_device(const DeviceSpec& spec, Precision precision, int local_rank = 0);

// Autocast to `precision` on `device` for its lifetime (nothing for fp32).
class PrecisionScope {
 public:
  PrecisionScope(c10::Device device, Precision precision);
  ~PrecisionScope();
  PrecisionScope(const PrecisionScope&) = delete;
  PrecisionScope& operator=(const PrecisionScope&) = delete;

 private:
  bool active_ = false;
};

}  // namespace teach::train
