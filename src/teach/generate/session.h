// A motion that grows one action at a time (TEACH's own order: each action is decoded from its
// text and the last P frames of the one before). A session decodes an action when it is
// appended and returns the frames that are final; what it returned never changes, and the
// concatenation of what it returns is generate() of the whole list, bit for bit (tests/generate/
// test_session.cpp). Alignment and Slerp only rewrite the new action's frames, so they are
// causal; grounding sees GroundingOptions::lookahead_frames past each chunk of chunk_frames
// (grounding.h), so with grounding on a session returns whole final chunks and holds back 60 to
// 69 frames until the next append or finish(). Methods that decode every action in one pass
// (Joint) cannot stream.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "teach/body/motion.h"
#include "teach/body/motion_result.h"
#include "teach/features/rfeats.h"
#include "teach/generate/generator.h"
#include "teach/generate/grounding.h"

namespace teach::generate {

struct SessionLimits {
  int64_t max_actions = 10000;
  int64_t max_frames = 100 * kMaxActionFrames;  // in total
};

class Session {
 public:
  // One-line error for a one-pass model or invalid options. The generator is shared: one model
  // serves many sessions, each used by one thread at a time.
  Session(std::shared_ptr<const Generator> gen, const GenerateOptions& opt, const SessionLimits& limits = {});

  // Decodes the action and returns the frames that became final (texts and lengths: the parts of
  // the actions they belong to). One-line errors for an invalid action, a limit or a finished session.
  body::MotionResult append(Action action);
  // The frames held back; the session then takes no more actions (reset() starts again).
  body::MotionResult finish();
  // Every frame returned so far.
  body::MotionResult motion() const;
  void reset();

  int64_t actions() const { return int64_t(actions_.size()); }
  int64_t frames() const { return out_.frames(); }                                  // returned so far
  int64_t pending_frames() const { return base_ + raw_.frames() - out_.frames(); }  // decoded, held back
  bool finished() const { return finished_; }
  // The most frames a session holds back after an append: grounding's look-ahead and a chunk
  // less one (69), or 0.
  int64_t held_back() const;

 private:
  body::MotionResult emit(int64_t to);  // final frames [frames(), to)
  body::MotionResult result(const body::Motion& m, int64_t first) const;

  std::shared_ptr<const Generator> gen_;
  GenerateOptions opt_;
  SessionLimits limits_;
  GroundingOptions ground_;
  DecodeState st_;
  features::RootIntegral root_;
  // The decoded motion before grounding, and its joints, from frame base_ on: the frames that a
  // later join or grounding window still reads (older ones are dropped, so an append costs the
  // same however long the session is).
  body::Motion raw_;
  std::vector<Vec3> raw_joints_;
  int64_t base_ = 0;
  body::Motion out_;  // the final frames, grounded
  std::vector<Action> actions_;
  bool finished_ = false;
};

}  // namespace teach::generate
