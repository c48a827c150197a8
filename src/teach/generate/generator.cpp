#include "teach/generate/generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <span>

#include "teach/body/fk.h"
#include "teach/core/error.h"
#include "teach/core/random.h"
#include "teach/core/text_rule.h"
#include "teach/features/rfeats.h"
#include "teach/generate/grounding.h"
#include "teach/geometry/rotation.h"
#include "teach/geometry/slerp.h"
#include "teach/runtime/runtime.h"

namespace teach::generate {
namespace {

using body::kNumJoints;

// aligning_bodies: turn the action's root by the heading difference and re-integrate its
// trajectory from the previous last frame. frames [begin, stop) of m; `last` = previous frame.
void align(body::Motion& m, int64_t last, int64_t begin, int64_t stop, bool turn) {
  Mat3 R;
  if (turn)
    R = geometry::rotation_z(geometry::axis_angle_heading(m.rots[begin * kNumJoints]) -
                             geometry::axis_angle_heading(m.rots[last * kNumJoints]));
  const Mat3 Rt = R.transpose();
  // Velocities of the segment (vel[0] = 0), turned by R2^T, then integrated from the last frame.
  double x = m.trans[last].x, y = m.trans[last].y, px = m.trans[begin].x, py = m.trans[begin].y;
  for (int64_t t = begin; t < stop; ++t) {
    const double vx = t == begin ? 0.0 : m.trans[t].x - px, vy = t == begin ? 0.0 : m.trans[t].y - py;
    px = m.trans[t].x, py = m.trans[t].y;
    x += turn ? vx * R(0, 0) + vy * R(1, 0) : vx;
    y += turn ? vx * R(0, 1) + vy * R(1, 1) : vy;
    m.trans[t].x = x, m.trans[t].y = y;
    if (turn) m.rots[t * kNumJoints] = Rt * m.rots[t * kNumJoints];
  }
}

// ActionFrame::travel: normalized features (frames x F) re-expressed in the frame turned by
// `angle` (features::turn_features on the unnormalized numbers). Only the root's velocity and
// rows (1..8) take the result: a constant channel's round trip through std + 1e-12 loses digits.
void turn_normalized(std::span<float> f, double angle, const features::Normalizer& norm) {
  std::vector<double> u(f.begin(), f.end());
  norm.unnormalize(u);
  features::turn_features(u, angle);
  norm.normalize(u);
  for (size_t t = 0; t < f.size(); t += features::kFeatureDim)
    for (size_t k = 1; k <= 8; ++k) f[t + k] = float(u[t + k]);
}

}  // namespace

void validate_actions(const std::vector<Action>& actions, const GenerateOptions& opt, int64_t P, int64_t max_frames,
                      int64_t max_total, int64_t first_number) {
  if (actions.empty()) throw Error("generate: no actions given");
  if (opt.slerp_window < 0 || opt.slerp_window > 120) throw Error("generate: the Slerp window must be 0..120 frames");
  int64_t total = 0;
  for (size_t i = 0; i < actions.size(); ++i) {
    const auto& a = actions[i];
    const std::string action = "action " + std::to_string(int64_t(i) + first_number);
    const std::string which = action + " (\"" + printable(a.text) + "\")";
    if (a.text.find_first_not_of(" \t\r\n") == std::string::npos)
      throw Error("generate: " + action + " has an empty text");
    checked_text(a.text, "generate: " + action);  // core/text_rule.h
    const int64_t need = std::max(opt.slerp_window, P) + 1;
    if (a.frames < need)
      throw Error("generate: " + which + " lasts " + std::to_string(a.frames) + " frames; it must exceed W = " +
                  std::to_string(opt.slerp_window) + " and P = " + std::to_string(P) + " frames (at least " +
                  std::to_string(need) + " frames, " + std::to_string(double(need) / 30.0).substr(0, 4) + " s)");
    if (a.frames > max_frames)
      throw Error("generate: " + which + " lasts " + std::to_string(a.frames) + " frames; at most " +
                  std::to_string(max_frames) + " frames (" + std::to_string(max_frames / 30) + " s) per action");
    total += a.frames;
  }
  if (total > max_total)
    throw Error("generate: the sequence is too long: these actions last " + std::to_string(total) +
                " frames, at most " + std::to_string(max_total) + " frames (" + std::to_string(max_total / 30) +
                " s) in one sequence");
}

void join_action(body::Motion& m, int64_t end, int64_t length, const GenerateOptions& opt) {
  const int64_t W = opt.slerp_window, begin = end + 1 + W, stop = end + 1 + length;
  if (opt.align != Align::none) align(m, end, begin, stop, opt.align == Align::full);
  if (W == 0) return;
  const auto w = geometry::slerp_weights(int(W));
  std::array<geometry::Quat, kNumJoints> q0, q1;
  for (int j = 0; j < kNumJoints; ++j) {
    q0[j] = geometry::matrix_to_quaternion(m.rots[end * kNumJoints + j]);
    q1[j] = geometry::matrix_to_quaternion(m.rots[begin * kNumJoints + j]);
  }
  for (int64_t k = 0; k < W; ++k) {
    for (int j = 0; j < kNumJoints; ++j)
      m.rots[(end + 1 + k) * kNumJoints + j] = geometry::quaternion_to_matrix(geometry::slerp(q0[j], q1[j], w[k]));
    m.trans[end + 1 + k] = (1 - w[k]) * m.trans[end] + w[k] * m.trans[begin];
  }
}

void align_and_slerp(body::Motion& m, const std::vector<int64_t>& lengths, const GenerateOptions& opt) {
  int64_t end = lengths[0] - 1;  // last frame of the previous action
  for (size_t i = 1; i < lengths.size(); ++i) {
    join_action(m, end, lengths[i], opt);
    end += lengths[i];
  }
}

Generator::Generator(const std::filesystem::path& model_path, std::shared_ptr<text::TextEncoder> text)
    : Generator(std::make_shared<infer::TeachNet>(formats::read_model_file(model_path), model_path.string()),
                std::move(text)) {}

Generator::Generator(std::shared_ptr<const infer::TeachNet> net, std::shared_ptr<text::TextEncoder> text)
    : net_(std::move(net)), norm_(net_->meta().feat_mean, net_->meta().feat_std), text_(std::move(text)) {
  formats::check_text_encoder(net_->meta(), text_->id(), net_->name());
}

void Generator::validate(const std::vector<Action>& actions, const GenerateOptions& opt) const {
  const auto& cfg = model_config();
  if (cfg.traits().one_pass)  // one pass over the whole sequence, bounded by the positional table
    validate_actions(actions, opt, cfg.past_frames(), kMaxActionFrames, net_->decoder().max_frames());
  else
    validate_actions(actions, opt, cfg.past_frames());
}

std::vector<float> Generator::latent(const float* mu, const float* logvar, DecodeState& st, const GenerateOptions& opt,
                                     const NoiseFn& noise) const {
  const int64_t D = model_config().latent_dim;
  std::vector<float> z(mu, mu + D);
  if (opt.mean) return z;
  std::vector<float> eps(static_cast<size_t>(D));
  if (noise)
    noise(st.draws, eps.data(), D);
  else
    st.stream.fill(eps.data(), D);
  ++st.draws;
  for (int64_t i = 0; i < D; ++i) z[i] = mu[i] + std::exp(logvar[i] * 0.5f) * eps[i];  // mu + sigma eps
  return z;
}

std::vector<float> Generator::decode_next(DecodeState& st, const Action& action, const GenerateOptions& opt,
                                          const NoiseFn& noise) const {
  const auto& cfg = model_config();
  if (cfg.traits().one_pass)
    throw Error("generate: a " + std::string(cfg.traits().name) +
                " model decodes every action in one pass, not one action at a time");
  const int64_t D = cfg.latent_dim, F = cfg.nfeats, P = cfg.hist_frames, W = opt.slerp_window;
  const int threads = opt.threads > 0 ? opt.threads : default_threads();
  thread_local infer::Workspace ws;
  std::vector<float> mu(static_cast<size_t>(D)), logvar(static_cast<size_t>(D));
  // ActionFrame::travel: each later action (and its past) is decoded in the frame of the
  // direction the previous one ended travelling in, then turned back into the first's frame.
  const bool turn = cfg.traits().past_conditioned && meta().action_frame == ActionFrame::travel;
  const bool later = st.actions > 0;
  if (turn && later) turn_normalized(st.past, st.angle, norm_);
  const auto tf = text_->encode(action.text, threads);
  net_->text_encoder().forward(tf->tokens.data(), tf->length, st.past.empty() ? nullptr : st.past.data(), mu.data(),
                               logvar.data(), ws, threads);
  const auto z = latent(mu.data(), logvar.data(), st, opt, noise);
  // The W frames before a later action are placeholders that Slerp fills after inversion.
  const int64_t gap = W > 0 && later ? W : 0, len = action.frames - gap;
  std::vector<float> feats(size_t((gap + len) * F), 0.0f);
  const std::span<float> decoded(feats.data() + gap * F, size_t(len * F));
  net_->decoder().forward(z.data(), len, decoded.data(), ws, threads);
  if (turn && later) turn_normalized(decoded, -st.angle, norm_);
  if (turn) {
    std::vector<double> u(decoded.begin(), decoded.end());
    norm_.unnormalize(u);
    st.angle = features::next_action_angle(u);
  }
  // The next action's past: this action's last P frames (as released, placeholders included
  // when the action is shorter than W + P).
  if (cfg.traits().past_conditioned) st.past.assign(feats.end() - P * F, feats.end());
  ++st.actions;
  return feats;
}

std::vector<std::vector<float>> Generator::decode_actions(const std::vector<Action>& actions,
                                                          const GenerateOptions& opt, const NoiseFn& noise) const {
  validate(actions, opt);
  DecodeState st(opt.seed);
  std::vector<std::vector<float>> out;
  if (!model_config().traits().one_pass) {
    for (const auto& a : actions) out.push_back(decode_next(st, a, opt, noise));
    return out;
  }
  // One pass over the ", "-joined texts.
  const auto& cfg = model_config();
  const int threads = opt.threads > 0 ? opt.threads : default_threads();
  thread_local infer::Workspace ws;
  std::vector<float> mu(static_cast<size_t>(cfg.latent_dim)), logvar(static_cast<size_t>(cfg.latent_dim));
  std::string text;
  int64_t total = 0;
  for (const auto& a : actions) text += (text.empty() ? "" : ", ") + a.text, total += a.frames;
  const auto tf = text_->encode(text, threads);
  net_->text_encoder().forward(tf->tokens.data(), tf->length, nullptr, mu.data(), logvar.data(), ws, threads);
  const auto z = latent(mu.data(), logvar.data(), st, opt, noise);
  out.emplace_back(size_t(total * cfg.nfeats));
  net_->decoder().forward(z.data(), total, out.back().data(), ws, threads);
  return out;
}

body::Motion Generator::postprocess(const std::vector<std::vector<float>>& parts, const std::vector<Action>& actions,
                                    const GenerateOptions& opt) const {
  std::vector<double> feats;
  for (const auto& p : parts) feats.insert(feats.end(), p.begin(), p.end());
  norm_.unnormalize(feats);
  auto m = features::features_to_motion(feats);
  std::vector<int64_t> lengths;
  for (const auto& a : actions) lengths.push_back(a.frames);
  if (!model_config().traits().one_pass) align_and_slerp(m, lengths, opt);
  if (opt.ground) ground_motion(m, meta().fps);
  return m;
}

body::MotionResult Generator::generate(const std::vector<Action>& actions, const GenerateOptions& opt,
                                       const NoiseFn& noise) const {
  return to_motion_result(postprocess(decode_actions(actions, opt, noise), actions, opt), actions, meta().fps);
}

body::MotionResult to_motion_result(const body::Motion& m, const std::vector<Action>& actions, double fps) {
  body::MotionResult r;
  r.fps = fps;
  r.frames = m.frames();
  r.rots.reserve(m.rots.size() * 9);
  for (const auto& R : m.rots) r.rots.insert(r.rots.end(), R.m.begin(), R.m.end());
  r.transl.reserve(m.trans.size() * 3);
  for (const auto& t : m.trans) r.transl.insert(r.transl.end(), {t.x, t.y, t.z});
  const auto joints = body::forward_kinematics(m.rots, m.trans);
  r.joints.reserve(joints.size() * 3);
  for (const auto& p : joints) r.joints.insert(r.joints.end(), {p.x, p.y, p.z});
  for (const auto& a : actions) r.texts.push_back(a.text), r.lengths.push_back(a.frames);
  body::validate(r);
  return r;
}

}  // namespace teach::generate
