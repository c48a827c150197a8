// Gradients averaged over the ranks while the backward pass runs: parameters are grouped in
// buckets (in reverse order, roughly the order backward produces their gradients); a hook on
// each parameter copies its gradient into its bucket, and a full bucket is all-reduced at once
// while backward continues. Buckets start in a fixed order on every rank, so the collectives
// of the ranks always match.
#pragma once

#include <ATen/core/Tensor.h>

#include <vector>

#include "teach_train/train/distributed.h"

namespace teach::train {

class GradientBuckets {
 public:
  GradientBuckets(ProcessGroup& pg, std::vector<at::Tensor> params, int64_t bucket_bytes = int64_t(4) << 20);
  ~GradientBuckets();
  GradientBuckets(const GradientBuckets&) = delete;
  GradientBuckets& operator=(const GradientBuckets&) = delete;

  // After backward(): starts what is left (parameters without a gradient count as zeros),
  // waits, and sets every parameter's gradient to the mean over the ranks.
  void finish();

 private:
  struct Slot {
    size_t bucket = 0;
    int64_t offset = 0;
    bool ready = false;
  };
  struct Bucket {
    at::Tensor flat;
    size_t pending = 0, size = 0;
    ProcessGroup::Work work;
  };
  void on_grad(size_t param, const at::Tensor& grad);
  void start_ready();

  ProcessGroup& pg_;
  std::vector<at::Tensor> params_;
  std::vector<unsigned> hooks_;
  std::vector<Slot> slots_;
  std::vector<Bucket> buckets_;
  size_t next_ = 0;  // the next bucket to start
};

}  // namespace teach::train
