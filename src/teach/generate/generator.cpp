#include "teach/generate/generator.h"

#include <torch/torch.h>

#include "teach/body/fk.h"
#include "teach/core/error.h"
#include "teach/geometry/rotation.h"
#include "teach/geometry/slerp.h"
#include "teach/train/trainer.h"

namespace teach::generate {
namespace {

// The z of the axis-angle of a root orientation: the released code's heading.
double heading(const at::Tensor& G0) { return geometry::axis_angle_heading(G0).item<double>(); }

// aligning_bodies: turn the action's root by the heading difference and re-integrate its
// trajectory from the previous last frame.
void align_full(at::Tensor rots, at::Tensor transl, const at::Tensor& last_R0, const at::Tensor& last_t) {
  const double offset = heading(rots[0][0]) - heading(last_R0);
  auto R = geometry::rotation_z(torch::tensor(offset, torch::kFloat64));
  auto G0 = rots.select(1, 0);
  G0.copy_(torch::matmul(R.transpose(0, 1), G0));
  auto vel = features::trajectory_velocity(transl.narrow(1, 0, 2));
  vel = torch::matmul(vel, R.narrow(0, 0, 2).narrow(1, 0, 2));  // rows v -> R2^T v
  transl.narrow(1, 0, 2).copy_(vel.cumsum(0) + last_t.narrow(0, 0, 2));
}

// align_trajectory: the same re-integration without the turn.
void align_translation(at::Tensor transl, const at::Tensor& last_t) {
  auto vel = features::trajectory_velocity(transl.narrow(1, 0, 2));
  transl.narrow(1, 0, 2).copy_(vel.cumsum(0) + last_t.narrow(0, 0, 2));
}

}  // namespace

void validate_actions(const std::vector<Action>& actions, const GenerateOptions& opt, int64_t P, int64_t max_frames,
                      int64_t max_total) {
  if (actions.empty()) throw Error("generate: no actions given");
  if (opt.slerp_window < 0 || opt.slerp_window > 120) throw Error("generate: the Slerp window must be 0..120 frames");
  int64_t total = 0;
  for (size_t i = 0; i < actions.size(); ++i) {
    const auto& a = actions[i];
    const std::string which = "action " + std::to_string(i + 1) + " (\"" + printable(a.text) + "\")";  // texts may hold newlines
    if (a.text.find_first_not_of(" \t\r\n") == std::string::npos) throw Error("generate: action " + std::to_string(i + 1) + " has an empty text");
    const int64_t need = std::max(opt.slerp_window, P) + 1;
    if (a.frames < need)
      throw Error("generate: " + which + " lasts " + std::to_string(a.frames) + " frames; it must exceed W = " +
                  std::to_string(opt.slerp_window) + " and P = " + std::to_string(P) + " frames (at least " +
                  std::to_string(need) + " frames, " + std::to_string(double(need) / 30.0).substr(0, 4) + " s)");
    if (a.frames > max_frames)
      throw Error("generate: " + which + " lasts " + std::to_string(a.frames) + " frames; at most " + std::to_string(max_frames) +
                  " frames (" + std::to_string(max_frames / 30) + " s) per action");
    total += a.frames;
  }
  if (total > max_total)
    throw Error("generate: the sequence is too long: these actions last " + std::to_string(total) + " frames, at most " +
                std::to_string(max_total) + " frames (" + std::to_string(max_total / 30) + " s) in one sequence");
}

void align_and_slerp(at::Tensor& rots, at::Tensor& transl, const std::vector<int64_t>& lengths, const GenerateOptions& opt) {
  const int64_t W = opt.slerp_window;
  int64_t end = lengths[0] - 1;  // last frame of the previous action
  for (size_t i = 1; i < lengths.size(); ++i) {
    const int64_t begin = end + 1 + W, stop = end + 1 + lengths[i];
    auto r = rots.narrow(0, begin, stop - begin), t = transl.narrow(0, begin, stop - begin);
    if (opt.align == Align::full) align_full(r, t, rots[end][0], transl[end]);
    else if (opt.align == Align::translation) align_translation(t, transl[end]);
    if (W > 0) {
      auto w = geometry::slerp_weights(W, torch::kFloat64);  // (W,)
      auto q0 = geometry::matrix_to_quaternion(rots[end]).unsqueeze(0).expand({W, 22, 4});
      auto q1 = geometry::matrix_to_quaternion(rots[begin]).unsqueeze(0).expand({W, 22, 4});
      auto q = geometry::slerp(q0, q1, w.unsqueeze(1).expand({W, 22}));
      rots.narrow(0, end + 1, W).copy_(geometry::quaternion_to_matrix(q));
      auto wt = w.unsqueeze(1);
      transl.narrow(0, end + 1, W).copy_((1 - wt) * transl[end].unsqueeze(0) + wt * transl[begin].unsqueeze(0));
    }
    end += lengths[i];
  }
}

Generator::Generator(const std::filesystem::path& model_path, std::shared_ptr<text::TextEncoder> text) : text_(std::move(text)) {
  nlohmann::json meta;
  model_ = train::load_model(model_path, &meta);
  model_->eval();
  const std::string m = meta.value("method", model_->cfg.is_teach() ? "teach" : "independent");
  method_ = m == "teach" ? Method::teach : m == "joint" ? Method::joint : Method::independent;
  if (method_ == Method::teach && !model_->cfg.is_teach()) throw Error("model " + model_path.string() + ": method teach needs a teach model");
  if (!meta.contains("feat_mean") || !meta.contains("feat_std"))
    throw Error("model " + model_path.string() + ": no feature statistics in the file (train it again with this teach)");
  norm_ = features::Normalizer(torch::tensor(meta["feat_mean"].get<std::vector<double>>(), torch::kFloat64),
                               torch::tensor(meta["feat_std"].get<std::vector<double>>(), torch::kFloat64));
  if (text_->dim() != model_->cfg.text_dim)
    throw Error("model " + model_path.string() + ": expects " + std::to_string(model_->cfg.text_dim) + "-d text features, the text encoder gives " +
                std::to_string(text_->dim()));
}

Generator::Generator(model::TeachModel model, Method method, features::Normalizer norm, std::shared_ptr<text::TextEncoder> text)
    : model_(std::move(model)), method_(method), norm_(std::move(norm)), text_(std::move(text)) {
  model_->eval();  // once here: generate() may then run from several threads
}

void Generator::validate(const std::vector<Action>& actions, const GenerateOptions& opt) const {
  const int64_t P = model_->cfg.is_teach() ? model_->cfg.hist_frames : 0;
  if (method_ == Method::joint)  // one pass over the whole sequence, bounded by the positional table
    validate_actions(actions, opt, P, kMaxActionFrames, model_->motiondecoder->sequence_pos_encoding->pe.size(0));
  else
    validate_actions(actions, opt, P);
}

std::vector<at::Tensor> Generator::decode_actions(const std::vector<Action>& actions, const GenerateOptions& opt) {
  validate(actions, opt);
  torch::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(opt.seed);
  const int64_t D = model_->cfg.latent_dim;
  auto latent = [&](const model::Distribution& q) {
    return opt.mean ? q.mu : q.sample(torch::randn({1, D}, gen));
  };
  std::vector<at::Tensor> out;
  if (method_ == Method::joint) {
    std::string text;
    int64_t total = 0;
    for (const auto& a : actions) text += (text.empty() ? "" : ", ") + a.text, total += a.frames;
    auto enc = text_->encode({text});
    auto z = latent(model_->textencoder(enc.features, enc.mask));
    out.push_back(model_->motiondecoder->forward(z, std::vector<int64_t>{total})[0]);
    return out;
  }
  at::Tensor past;
  const int64_t W = opt.slerp_window, P = model_->cfg.hist_frames;
  for (size_t i = 0; i < actions.size(); ++i) {
    auto enc = text_->encode({actions[i].text});
    auto q = method_ == Method::teach ? model_->textencoder(enc.features, enc.mask, past)
                                      : model_->textencoder(enc.features, enc.mask);
    const int64_t len = actions[i].frames - (W > 0 && i > 0 ? W : 0);
    at::Tensor feats = model_->motiondecoder->forward(latent(q), std::vector<int64_t>{len})[0];  // (len, 135)
    // The W frames before an action are placeholders that Slerp fills after inversion.
    if (W > 0 && i > 0) feats = torch::cat({torch::zeros({W, feats.size(1)}, feats.options()), feats});
    // The next action's past: this action's last P frames (as released, placeholders included
    // when the action is shorter than W + P).
    if (method_ == Method::teach) past = feats.narrow(0, feats.size(0) - P, P).unsqueeze(0);
    out.push_back(feats);
  }
  return out;
}

io::MotionResult Generator::generate(const std::vector<Action>& actions, const GenerateOptions& opt) {
  auto parts = decode_actions(actions, opt);
  auto feats = norm_.unnormalize(torch::cat(parts).to(torch::kFloat64));
  auto m = features::features_to_motion(feats);
  std::vector<int64_t> lengths;
  for (const auto& a : actions) lengths.push_back(a.frames);
  if (method_ != Method::joint) align_and_slerp(m.rots, m.trans, lengths, opt);
  return to_motion_result(m.rots, m.trans, actions);
}

io::MotionResult to_motion_result(const at::Tensor& rots_in, const at::Tensor& transl_in, const std::vector<Action>& actions, double fps) {
  auto rots = rots_in.to(torch::kFloat64).contiguous(), transl = transl_in.to(torch::kFloat64).contiguous();
  auto joints = body::forward_kinematics(rots, transl).contiguous();
  io::MotionResult r;
  r.fps = fps;
  r.frames = rots.size(0);
  r.rots.assign(rots.data_ptr<double>(), rots.data_ptr<double>() + rots.numel());
  r.transl.assign(transl.data_ptr<double>(), transl.data_ptr<double>() + transl.numel());
  r.joints.assign(joints.data_ptr<double>(), joints.data_ptr<double>() + joints.numel());
  for (const auto& a : actions) r.texts.push_back(a.text), r.lengths.push_back(a.frames);
  io::validate(r);
  return r;
}

}  // namespace teach::generate
