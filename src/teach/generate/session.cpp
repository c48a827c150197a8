#include "teach/generate/session.h"

#include <algorithm>

#include "teach/body/fk.h"
#include "teach/core/error.h"

namespace teach::generate {

using body::kNumJoints;

Session::Session(std::shared_ptr<const Generator> gen, const GenerateOptions& opt, const SessionLimits& limits)
    : gen_(std::move(gen)), opt_(opt), limits_(limits), st_(opt.seed) {
  if (gen_->model_config().traits().one_pass)
    throw Error("session: a " + std::string(gen_->model_config().traits().name) +
                " model decodes all its actions in one pass and cannot grow one action at a time (use teach or "
                "independent)");
  if (opt.slerp_window < 0 || opt.slerp_window > 120) throw Error("session: the Slerp window must be 0..120 frames");
  if (limits.max_actions < 1 || limits.max_frames < 1) throw Error("session: its limits must be positive");
}

int64_t Session::held_back() const { return opt_.ground ? ground_.lookahead_frames + ground_.chunk_frames - 1 : 0; }

void Session::reset() {
  st_ = DecodeState(opt_.seed);
  root_ = {};
  raw_ = {}, raw_joints_.clear(), base_ = 0;
  out_ = {};
  actions_.clear();
  finished_ = false;
}

body::MotionResult Session::append(Action action) {
  if (finished_) throw Error("session: it is finished; reset() starts a new motion");
  if (actions() >= limits_.max_actions)
    throw Error("session: at most " + std::to_string(limits_.max_actions) +
                (limits_.max_actions == 1 ? " action" : " actions") + " in one session");
  const int64_t total = base_ + raw_.frames();
  if (action.frames > limits_.max_frames - total)
    throw Error("session: at most " + std::to_string(limits_.max_frames) + " frames (" +
                std::to_string(limits_.max_frames / 30) + " s) in one session; it has " + std::to_string(total) +
                " and this action lasts " + std::to_string(action.frames));
  validate_actions({action}, opt_, gen_->model_config().past_frames(), kMaxActionFrames, limits_.max_frames,
                   actions() + 1);
  std::replace(action.text.begin(), action.text.end(), '\t', ' ');  // the text rule (core/text_rule.h)
  const auto part = gen_->decode_next(st_, action, opt_);
  std::vector<double> u(part.begin(), part.end());
  gen_->normalizer().unnormalize(u);
  const int64_t first = raw_.frames();  // this action's first frame in raw_
  features::append_features_to_motion(u, raw_, root_);
  if (!actions_.empty()) join_action(raw_, first - 1, action.frames, opt_);
  actions_.push_back(action);
  const auto joints = body::forward_kinematics(std::span(raw_.rots).subspan(size_t(first * kNumJoints)),
                                               std::span(raw_.trans).subspan(size_t(first)));
  raw_joints_.insert(raw_joints_.end(), joints.begin(), joints.end());
  const int64_t decoded = base_ + raw_.frames();
  return emit(opt_.ground ? final_frames(decoded, ground_) : decoded);
}

body::MotionResult Session::finish() {
  if (finished_) throw Error("session: it is finished; reset() starts a new motion");
  if (actions_.empty()) throw Error("session: no actions to finish");
  finished_ = true;
  return emit(base_ + raw_.frames());
}

body::MotionResult Session::emit(int64_t to) {
  const int64_t from = frames();
  to = std::max(to, from);
  body::Motion part;
  for (int64_t t = from; t < to; ++t) {
    const int64_t r = t - base_;
    part.rots.insert(part.rots.end(), raw_.rots.begin() + r * kNumJoints, raw_.rots.begin() + (r + 1) * kNumJoints);
    part.trans.push_back(raw_.trans[size_t(r)]);
  }
  if (opt_.ground && to > from) {
    const auto off = bounded_floor_offsets(raw_joints_, base_, from, to, gen_->meta().fps, ground_);
    for (int64_t t = 0; t < to - from; ++t) part.trans[size_t(t)].z += off[size_t(t)];
  }
  out_.rots.insert(out_.rots.end(), part.rots.begin(), part.rots.end());
  out_.trans.insert(out_.trans.end(), part.trans.begin(), part.trans.end());
  // Keep the frames a later view or join reads: lookback_frames before the first frame not yet
  // returned (a chunk's start), and the last frame (the next action joins it).
  const int64_t keep = std::min(to - ground_.lookback_frames, base_ + raw_.frames() - 1);
  if (keep > base_) {
    const int64_t drop = keep - base_;
    raw_.rots.erase(raw_.rots.begin(), raw_.rots.begin() + drop * kNumJoints);
    raw_.trans.erase(raw_.trans.begin(), raw_.trans.begin() + drop);
    raw_joints_.erase(raw_joints_.begin(), raw_joints_.begin() + drop * kNumJoints);
    base_ = keep;
  }
  return result(part, from);
}

body::MotionResult Session::result(const body::Motion& m, int64_t first) const {
  // The parts of the actions that frames [first, first + m.frames()) belong to.
  if (m.frames() == 0) {  // an append shorter than what is held back returns no frames yet
    body::MotionResult empty;
    empty.fps = gen_->meta().fps;
    return empty;
  }
  std::vector<Action> parts;
  int64_t begin = 0;
  for (const auto& a : actions_) {
    const int64_t lo = std::max(begin, first), hi = std::min(begin + a.frames, first + m.frames());
    if (hi > lo) parts.push_back({a.text, hi - lo});
    begin += a.frames;
  }
  return to_motion_result(m, parts, gen_->meta().fps);
}

body::MotionResult Session::motion() const { return result(out_, 0); }

}  // namespace teach::generate
