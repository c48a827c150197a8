#include "teach_train/train/device.h"

#include <ATen/autocast_mode.h>
#include <torch/cuda.h>
#include <torch/version.h>

#include "teach/core/error.h"

namespace teach::train {
namespace {

// LibTorch 2.4 replaced the CUDA-only autocast setters by per-device ones (the old ones are
// deprecated, an error under -Werror).
#if TORCH_VERSION_MAJOR > 2 || (TORCH_VERSION_MAJOR == 2 && TORCH_VERSION_MINOR >= 4)
void set_cuda_autocast(bool on) {
  at::autocast::set_autocast_enabled(at::kCUDA, on);
  at::autocast::set_autocast_dtype(at::kCUDA, at::kBFloat16);
}
#else
void set_cuda_autocast(bool on) {
  at::autocast::set_enabled(on);
  at::autocast::set_autocast_gpu_dtype(at::kBFloat16);
}
#endif

}  // namespace

c10::Device resolve_device(const DeviceSpec& spec, Precision precision, int local_rank) {
  if (spec.kind == DeviceKind::cpu) {
    if (precision == Precision::bf16)
      throw Error("train: --precision bf16 needs --device cuda (on CPU it was not measured to help)");
    return c10::Device(c10::kCPU);
  }
  if (!torch::cuda::is_available())
    throw Error("train: --device " + spec.str() + " but " +
                (torch::cuda::device_count() == 0 ? std::string("this LibTorch has no CUDA or no GPU is visible")
                                                  : std::string("CUDA is not usable")));
  const auto n = int(torch::cuda::device_count());
  const int index = spec.index < 0 ? local_rank : spec.index;
  if (index >= n)
    throw Error("train: --device " + spec.str() + " needs CUDA device " + std::to_string(index) + " but " +
                std::to_string(n) + " are visible");
  return c10::Device(c10::kCUDA, c10::DeviceIndex(index));
}

PrecisionScope::PrecisionScope(c10::Device device, Precision precision)
    : active_(device.is_cuda() && precision == Precision::bf16) {
  if (active_) set_cuda_autocast(true);
}

PrecisionScope::~PrecisionScope() {
  if (!active_) return;
  set_cuda_autocast(false);
  at::autocast::clear_cache();
}

}  // namespace teach::train
