#include "teach_train/train/batch_prefetch.h"

namespace teach::train {

model::PairBatch BatchPrefetch::get(int64_t step, bool next) {
  model::PairBatch b;
  if (pending_.valid() && pending_step_ == step) {
    b = pending_.get();
  } else {
    idle();
    b = make_(step);
  }
  if (next) {
    pending_step_ = step + 1;
    pending_ = std::async(std::launch::async, make_, step + 1);
  }
  return b;
}

void BatchPrefetch::idle() {
  if (pending_.valid()) pending_.wait();
}

}  // namespace teach::train
