#include "teach_train/train/gradient_buckets.h"

#include <torch/torch.h>

namespace teach::train {

GradientBuckets::GradientBuckets(ProcessGroup& pg, std::vector<at::Tensor> params, int64_t bucket_bytes)
    : pg_(pg), params_(std::move(params)), slots_(params_.size()) {
  int64_t filled = bucket_bytes;
  std::vector<int64_t> sizes;
  for (size_t k = params_.size(); k-- > 0;) {
    const int64_t bytes = params_[k].numel() * int64_t(params_[k].element_size());
    if (filled + bytes > bucket_bytes && filled > 0) {
      buckets_.emplace_back();
      sizes.push_back(0);
      filled = 0;
    }
    slots_[k] = {buckets_.size() - 1, sizes.back(), false};
    sizes.back() += params_[k].numel();
    buckets_.back().size++;
    filled += bytes;
  }
  for (size_t b = 0; b < buckets_.size(); ++b) {
    buckets_[b].flat = torch::empty({sizes[b]}, params_[0].options().requires_grad(false));
    buckets_[b].pending = buckets_[b].size;
  }
  for (size_t k = 0; k < params_.size(); ++k)
    hooks_.push_back(params_[k].register_hook([this, k](const at::Tensor& g) { on_grad(k, g); }));
}

GradientBuckets::~GradientBuckets() {
  for (size_t k = 0; k < params_.size(); ++k) params_[k].remove_hook(hooks_[k]);
}

void GradientBuckets::on_grad(size_t k, const at::Tensor& grad) {
  auto& s = slots_[k];
  auto& b = buckets_[s.bucket];
  b.flat.narrow(0, s.offset, grad.numel()).copy_(grad.reshape(-1));
  s.ready = true;
  --b.pending;
  start_ready();
}

void GradientBuckets::start_ready() {
  while (next_ < buckets_.size() && buckets_[next_].pending == 0) {
    buckets_[next_].work = pg_.allreduce_sum_async(buckets_[next_].flat);
    ++next_;
  }
}

void GradientBuckets::finish() {
  for (size_t k = 0; k < params_.size(); ++k) {
    auto& s = slots_[k];
    if (s.ready) continue;
    buckets_[s.bucket].flat.narrow(0, s.offset, params_[k].numel()).zero_();
    s.ready = true;
    --buckets_[s.bucket].pending;
  }
  start_ready();
  torch::NoGradGuard no_grad;
  for (auto& b : buckets_) {
    pg_.wait(b.work);
    b.flat.div_(double(pg_.size()));
    b.work.reset();
    b.pending = b.size;
  }
  for (size_t k = 0; k < params_.size(); ++k) {
    auto& s = slots_[k];
    auto mean = buckets_[s.bucket].flat.narrow(0, s.offset, params_[k].numel()).view(params_[k].sizes());
    if (params_[k].grad().defined())
      params_[k].mutable_grad().copy_(mean);
    else
      params_[k].mutable_grad() = mean.clone();
    s.ready = false;
  }
  next_ = 0;
}

}  // namespace teach::train
