// A loader thread: while step s trains, the batch of step s + 1 is assembled (text features,
// crops, padding, the copy to the device).
#pragma once

#include <cstdint>
#include <functional>
#include <future>

#include "teach_train/model/losses.h"

namespace teach::train {

class BatchPrefetch {
 public:
  using Make = std::function<model::PairBatch(int64_t step)>;
  explicit BatchPrefetch(Make make) : make_(std::move(make)) {}
  ~BatchPrefetch() { idle(); }
  BatchPrefetch(const BatchPrefetch&) = delete;
  BatchPrefetch& operator=(const BatchPrefetch&) = delete;

  // The batch of `step` (made now unless it was prepared), then, with `next`, starts
  // preparing step + 1.
  model::PairBatch get(int64_t step, bool next);
  // Waits for the batch in preparation: the text encoder is then free for another caller.
  void idle();

 private:
  Make make_;
  int64_t pending_step_ = -1;
  std::future<model::PairBatch> pending_;
};

}  // namespace teach::train
