#include "teach_train/model/forward_seq.h"

#include <torch/torch.h>

#include <span>

#include "teach/features/normalization.h"
#include "teach/features/rfeats.h"
#include "teach_train/model/losses.h"

namespace teach::model {
namespace {

// [1, L, dim] token features and [1, L] mask of one text (L = max(1, tokens)).
std::pair<at::Tensor, at::Tensor> one_text(text::TextEncoder& enc, const std::string& t) {
  const auto f = enc.encode(t);
  const int64_t L = std::max<int64_t>(1, f->length), D = enc.dim();
  auto feats = torch::zeros({1, L, D});
  auto mask = torch::zeros({1, L}, torch::kBool);
  if (f->length > 0) {
    feats[0].narrow(0, 0, f->length).copy_(torch::from_blob(const_cast<float*>(f->tokens.data()), {f->length, D}));
    mask[0].narrow(0, 0, f->length).fill_(true);
  }
  return {feats, mask};
}

}  // namespace

std::vector<at::Tensor> forward_seq(TeachModel& m, text::TextEncoder& text, const std::vector<teach::Action>& actions,
                                    int64_t W, bool mean, const generate::NoiseFn& noise,
                                    const formats::ModelMeta* meta) {
  torch::NoGradGuard no_grad;
  m->eval();
  const int64_t D = m->cfg.latent_dim, P = m->cfg.hist_frames;
  size_t draws = 0;
  auto latent = [&](const Distribution& q) {
    if (mean) return q.mu;
    auto eps = torch::empty({1, D});
    noise(draws++, eps.data_ptr<float>(), D);
    return q.sample(eps);
  };
  std::vector<at::Tensor> out;
  const auto& method = m->cfg.traits();
  if (method.one_pass) {
    std::string t;
    int64_t total = 0;
    for (const auto& a : actions) t += (t.empty() ? "" : ", ") + a.text, total += a.frames;
    auto [feats, mask] = one_text(text, t);
    auto z = latent(m->textencoder(feats, mask));
    out.push_back(m->motiondecoder->forward(z, std::vector<int64_t>{total})[0]);
    return out;
  }
  const bool turn = method.past_conditioned && meta && meta->action_frame == ActionFrame::travel;
  at::Tensor mean_t, divisor_t;
  if (turn)
    std::tie(mean_t, divisor_t) =
        normalization_tensors(features::Normalizer(meta->feat_mean, meta->feat_std), torch::kFloat64);
  // [1, T, F] normalized features turned by `angle`, in double as the core turns them.
  auto turned = [&](const at::Tensor& x, double angle) {
    return turn_normalized_features(x.to(torch::kFloat64), torch::full({1}, angle, torch::kFloat64), mean_t, divisor_t)
        .to(torch::kFloat32);
  };
  at::Tensor past;
  double angle = 0;
  for (size_t i = 0; i < actions.size(); ++i) {
    if (turn && i > 0) past = turned(past, angle);
    auto [feats, mask] = one_text(text, actions[i].text);
    auto q = method.past_conditioned ? m->textencoder(feats, mask, past) : m->textencoder(feats, mask);
    const int64_t gap = W > 0 && i > 0 ? W : 0;
    at::Tensor f = m->motiondecoder->forward(latent(q), std::vector<int64_t>{actions[i].frames - gap})[0];
    if (turn && i > 0) f = turned(f.unsqueeze(0), -angle)[0];
    if (turn) {  // where this action ends travelling, from its unnormalized frames
      const auto u = (f.to(torch::kFloat64) * divisor_t + mean_t).contiguous();
      angle = features::next_action_angle(std::span<const double>(u.data_ptr<double>(), size_t(u.numel())));
    }
    if (gap) f = torch::cat({torch::zeros({gap, f.size(1)}, f.options()), f});
    if (method.past_conditioned) past = f.narrow(0, f.size(0) - P, P).unsqueeze(0);
    out.push_back(f);
  }
  return out;
}

}  // namespace teach::model
