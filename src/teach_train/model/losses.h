// TEACH's training objective (DEFINITIONS §5) and one training forward pass over a batch of pairs.
#pragma once

#include <ATen/core/Tensor.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "teach/features/normalization.h"
#include "teach_train/model/teach_model.h"

namespace teach::model {

// A batch of pairs, features normalized. For TEACH, action 0 and action 1 (its transition
// included) are separate padded tensors; for the TEMOS baselines only action 0 is used (a
// single segment for Independent, the whole pair with ", "-joined texts for Joint).
struct PairBatch {
  at::Tensor text_0, mask_0, text_1, mask_1;  // token features [B, L, text_dim] and masks
  at::Tensor motion_0, motion_1;              // [B, T_i, nfeats], zero padded
  std::vector<int64_t> len_0, len_1;
  // ActionFrame::travel: action 1's features are in its own direction of travel, turned by
  // turn_1 [B] (radians) from action 0's; its past (the model's last P frames of action 0) is
  // turned the same way, which needs the normalization (feat_mean, feat_std [nfeats], as
  // turn_normalized_features takes them).
  // Undefined: action 1 shares action 0's frame (released).
  at::Tensor turn_1, feat_mean, feat_std;
};

// Normalized features [B, T, 135] re-expressed in frames turned by angle [B] (radians): the
// differentiable twin of features::turn_features, between unnormalizing and normalizing again
// (mean and std [135]; std as the divisor, the Normalizer's std + 1e-12).
at::Tensor turn_normalized_features(const at::Tensor& x, const at::Tensor& angle, const at::Tensor& mean,
                                    const at::Tensor& std);
// A Normalizer as turn_normalized_features takes it: {mean, std + 1e-12} [135] of type `dtype`.
std::pair<at::Tensor, at::Tensor> normalization_tensors(const features::Normalizer& norm, at::ScalarType dtype);

// Smooth L1 over the unpadded frames: mean per sequence, then over the batch.
at::Tensor masked_smooth_l1(const at::Tensor& pred, const at::Tensor& target, const std::vector<int64_t>& lengths);
// How much the body moves within each sequence: the standard deviation over its unpadded
// frames of every joint-rotation channel (features 9..134, DEFINITIONS §2), averaged over the
// channels and the batch. A decoder that regresses a text's motions to their mean over phase
// moves far less than its targets do.
at::Tensor masked_joint_amplitude(const at::Tensor& x, const std::vector<int64_t>& lengths);
// masked_smooth_l1 of the frame-to-frame differences x[t] - x[t-1] over each sequence's frames.
at::Tensor masked_velocity_l1(const at::Tensor& pred, const at::Tensor& target, const std::vector<int64_t>& lengths);
// KL(q || p) of diagonal Gaussians, mean over batch and latent dimensions; p undefined = N(0, I).
at::Tensor kl_divergence(const Distribution& q, const Distribution* p = nullptr);

struct LossWeights {
  double recons = 1.0, kl = 1e-5, latent = 1e-5;
  double recons_text = 1.0;  // the text branch's reconstruction, relative to `recons`
  double velocity = 0.0;     // frame differences ("velocity_text_i", "velocity_motion_i"); 0: no such terms
};

// Every term by name ("recons_text_0", "recons_motion_0", "kl_text_motion_0", ...,
// "latent_0", ...) and "total". Draws noise in the order: z_text_0, z_text_1, z_motion_0,
// z_motion_1 (TEACH) or z_text_0, z_motion_0 (TEMOS). `branches`, when given, receives what
// each branch ("text_0", "motion_0", ...) encoded and decoded, for validation to look at.
struct BranchOutputs {
  std::map<std::string, Distribution> encoded;
  std::map<std::string, at::Tensor> decoded;
};
std::map<std::string, at::Tensor> training_losses(TeachModel& model, const PairBatch& batch, const NoiseFn& noise,
                                                  const LossWeights& w = {}, BranchOutputs* branches = nullptr);

}  // namespace teach::model
