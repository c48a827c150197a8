#include "teach_train/model/losses.h"

#include <torch/torch.h>

#include "teach/core/error.h"

namespace teach::model {

at::Tensor masked_smooth_l1(const at::Tensor& pred, const at::Tensor& target, const std::vector<int64_t>& lengths) {
  if (pred.sizes() != target.sizes()) throw Error("loss: prediction and target shapes differ");
  auto mask = lengths_to_mask(lengths, pred.size(1), pred.device()).to(pred.dtype()).unsqueeze(-1);  // [B, T, 1]
  auto per = torch::nn::functional::smooth_l1_loss(
      pred, target, torch::nn::functional::SmoothL1LossFuncOptions().reduction(torch::kNone));
  auto len = torch::tensor(lengths, pred.options());
  auto per_seq = (per * mask).sum({1, 2}) / (len * double(pred.size(2)));
  return per_seq.mean();
}

at::Tensor masked_velocity_l1(const at::Tensor& pred, const at::Tensor& target, const std::vector<int64_t>& lengths) {
  if (pred.sizes() != target.sizes() || pred.dim() != 3)
    throw Error("velocity loss: prediction and target shapes differ");
  std::vector<int64_t> steps;
  for (auto l : lengths) {
    if (l < 2) throw Error("velocity loss: a sequence needs at least 2 frames");
    steps.push_back(l - 1);
  }
  const int64_t T = pred.size(1);
  auto diff = [&](const at::Tensor& x) { return x.narrow(1, 1, T - 1) - x.narrow(1, 0, T - 1); };
  return masked_smooth_l1(diff(pred), diff(target), steps);
}

at::Tensor masked_joint_amplitude(const at::Tensor& x, const std::vector<int64_t>& lengths) {
  if (x.dim() != 3 || x.size(2) != 135 || x.size(0) != static_cast<int64_t>(lengths.size()))
    throw Error("joint amplitude: expected features [B, T, 135] and B lengths");
  std::vector<at::Tensor> per;
  for (int64_t i = 0; i < x.size(0); ++i) {
    if (lengths[i] < 2) throw Error("joint amplitude: a sequence needs at least 2 frames");
    per.push_back(x[i].narrow(0, 0, lengths[i]).narrow(1, 9, 126).std(0, /*unbiased=*/false).mean());
  }
  return torch::stack(per).mean();
}

at::Tensor kl_divergence(const Distribution& q, const Distribution* p) {
  // KL(N(m1, s1) || N(m2, s2)) = log(s2 / s1) + (s1^2 + (m1 - m2)^2) / (2 s2^2) - 1/2
  if (!p) return (0.5 * (q.logvar.exp() + q.mu.pow(2) - 1.0 - q.logvar)).mean();
  auto kl = 0.5 * (p->logvar - q.logvar) + (q.logvar.exp() + (q.mu - p->mu).pow(2)) / (2.0 * p->logvar.exp()) - 0.5;
  return kl.mean();
}

at::Tensor turn_normalized_features(const at::Tensor& x, const at::Tensor& angle, const at::Tensor& mean,
                                    const at::Tensor& std) {
  if (x.dim() != 3 || x.size(2) != 135 || angle.dim() != 1 || angle.size(0) != x.size(0))
    throw Error("turn_normalized_features: expected features [B, T, 135] and angles [B]");
  // Only the root's velocity (1, 2) and its first two rows (3..8) turn; the rest pass through.
  const auto m = mean.narrow(0, 1, 8), d = std.narrow(0, 1, 8);
  const auto u = x.narrow(2, 1, 8) * d + m;
  const auto c = angle.cos().view({-1, 1, 1}), s = angle.sin().view({-1, 1, 1});
  // Pairs (a, b) = (vel_x, vel_y) and the root's rows 0 and 1: a' = c a + s b, b' = -s a + c b.
  const auto a = torch::cat({u.narrow(2, 0, 1), u.narrow(2, 2, 3)}, 2);
  const auto b = torch::cat({u.narrow(2, 1, 1), u.narrow(2, 5, 3)}, 2);
  const auto ta = c * a + s * b, tb = c * b - s * a;
  const auto turned = torch::cat({ta.narrow(2, 0, 1), tb.narrow(2, 0, 1), ta.narrow(2, 1, 3), tb.narrow(2, 1, 3)}, 2);
  return torch::cat({x.narrow(2, 0, 1), (turned - m) / d, x.narrow(2, 9, x.size(2) - 9)}, 2);
}

std::pair<at::Tensor, at::Tensor> normalization_tensors(const features::Normalizer& norm, at::ScalarType dtype) {
  auto divisor = norm.std();
  for (auto& d : divisor) d += features::Normalizer::kStdEps;
  return {torch::tensor(norm.mean(), torch::kFloat64).to(dtype), torch::tensor(divisor, torch::kFloat64).to(dtype)};
}

std::map<std::string, at::Tensor> training_losses(TeachModel& model, const PairBatch& b, const NoiseFn& noise,
                                                  const LossWeights& w, BranchOutputs* branches) {
  const auto& cfg = model->cfg;
  const int64_t B = b.motion_0.size(0), D = cfg.latent_dim;
  std::map<std::string, at::Tensor> out;
  // A pair as two actions, the second conditioned on the first's past (TEACH), or one (TEMOS).
  const bool teach = cfg.traits().past_conditioned;
  const int n_actions = teach ? 2 : 1;

  std::vector<Distribution> q_text(n_actions), q_motion;
  std::vector<at::Tensor> z_text(n_actions), x_text(n_actions), z_motion;
  // Text branch: action 0, then (TEACH) action 1 conditioned on the model's own last P frames.
  q_text[0] = model->textencoder(b.text_0, b.mask_0);
  z_text[0] = q_text[0].sample(noise(B, D));
  x_text[0] = model->motiondecoder(z_text[0], b.len_0);
  if (teach) {
    const int64_t P = cfg.hist_frames;
    std::vector<at::Tensor> past;
    for (int64_t i = 0; i < B; ++i) {
      if (b.len_0[i] < P)
        throw Error("training: action 0 of pair " + std::to_string(i) + " is shorter than P = " + std::to_string(P));
      past.push_back(x_text[0][i].narrow(0, b.len_0[i] - P, P));
    }
    auto past_1 = torch::stack(past);
    if (b.turn_1.defined()) past_1 = turn_normalized_features(past_1, b.turn_1, b.feat_mean, b.feat_std);
    q_text[1] = model->textencoder(b.text_1, b.mask_1, past_1);
    z_text[1] = q_text[1].sample(noise(B, D));
    x_text[1] = model->motiondecoder(z_text[1], b.len_1);
  }
  const std::vector<const at::Tensor*> motions = {&b.motion_0, &b.motion_1};
  const std::vector<const std::vector<int64_t>*> lens = {&b.len_0, &b.len_1};
  if (cfg.motion_branch) {
    for (int i = 0; i < n_actions; ++i) {
      q_motion.push_back(model->motionencoder(*motions[i], *lens[i]));
      z_motion.push_back(q_motion[i].sample(noise(B, D)));
    }
  }
  at::Tensor total = torch::zeros({}, b.motion_0.options());
  for (int i = 0; i < n_actions; ++i) {
    const auto s = std::to_string(i);
    // What both branches of action i add alike: the outputs handed out, the frame-difference term.
    auto branch = [&](const std::string& name, const Distribution& q, const at::Tensor& x) {
      if (branches) {
        branches->encoded[name] = q;
        branches->decoded[name] = x;
      }
      if (w.velocity > 0) {
        out["velocity_" + name] = masked_velocity_l1(x, *motions[i], *lens[i]);
        total = total + w.velocity * out["velocity_" + name];
      }
    };
    branch("text_" + s, q_text[i], x_text[i]);
    out["recons_text_" + s] = masked_smooth_l1(x_text[i], *motions[i], *lens[i]);
    total = total + w.recons * w.recons_text * out["recons_text_" + s];
    out["kl_text_" + s] = kl_divergence(q_text[i]);
    total = total + w.kl * out["kl_text_" + s];
    if (!cfg.motion_branch) continue;
    auto x_motion = model->motiondecoder(z_motion[i], *lens[i]);
    branch("motion_" + s, q_motion[i], x_motion);
    out["recons_motion_" + s] = masked_smooth_l1(x_motion, *motions[i], *lens[i]);
    out["kl_text_motion_" + s] = kl_divergence(q_text[i], &q_motion[i]);
    out["kl_motion_text_" + s] = kl_divergence(q_motion[i], &q_text[i]);
    out["kl_motion_" + s] = kl_divergence(q_motion[i]);
    out["latent_" + s] = torch::nn::functional::smooth_l1_loss(z_text[i], z_motion[i]);
    total = total + w.recons * out["recons_motion_" + s] +
            w.kl * (out["kl_text_motion_" + s] + out["kl_motion_text_" + s] + out["kl_motion_" + s]) +
            w.latent * out["latent_" + s];
  }
  out["total"] = total;
  return out;
}

}  // namespace teach::model
