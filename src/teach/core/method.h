// What each generation method is (the paper's TEACH and its two baselines, DEFINITIONS §6): one
// row per method, read by every layer that treats methods differently (the model config's
// architecture, the text encoder's past frames, the decode loop, the boundary policy, the frame
// limits, training's samples and texts). Adding a method is a value of teach::Method and a row
// here; docs/ARCHITECTURE.md ("Adding a method") says what else a new kind of loop needs.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "teach/teach.hpp"  // Method

namespace teach {

struct MethodTraits {
  Method id;
  std::string_view name;  // CLI, model files, configs, the APIs
  // The network's architecture as the released configs' "kind" names it: "teach" (q_text reads
  // past frames) or "temos".
  std::string_view kind;
  // q_text(text_i | last P frames of action i-1): the text encoder reads the previous action's
  // last frames (TEACH). Otherwise each action is encoded from its text alone.
  bool past_conditioned;
  // One decoder pass over the whole sequence from the ", "-joined texts (Joint): no boundaries to
  // align or Slerp, the length bounded by the positional table, nothing to stream. Otherwise one
  // pass per action, each aligned to the previous one and Slerped over W frames.
  bool one_pass;
  // Training samples: pairs of consecutive segments (TEACH, Joint) or single segments (Independent).
  bool trains_on_pairs;
  std::string_view summary;  // one line for --help and the docs
};

inline constexpr std::array<MethodTraits, 3> kMethodTraits{{
    {Method::teach, "teach", "teach", true, false, true,
     "TEACH: each action from its text and the last P frames of the one before"},
    {Method::independent, "independent", "temos", false, false, false,
     "Independent: TEMOS on each action alone, aligned and Slerped at the boundaries"},
    {Method::joint, "joint", "temos", false, true, true,
     "Joint: TEMOS on the joined texts in one pass over the whole sequence"},
}};

constexpr const MethodTraits& traits(Method m) {
  for (const auto& t : kMethodTraits)
    if (t.id == m) return t;
  return kMethodTraits[0];  // unreachable: every Method has a row (static_assert below)
}

// The frames of the previous action the text encoder reads: P for a past-conditioned method.
constexpr int64_t past_frames(Method m, int64_t hist_frames) { return traits(m).past_conditioned ? hist_frames : 0; }

namespace detail {
constexpr bool every_method_has_one_row() {
  for (size_t i = 0; i < kMethodTraits.size(); ++i)
    if (size_t(kMethodTraits[i].id) != i) return false;
  return true;
}
static_assert(every_method_has_one_row(), "kMethodTraits: one row per Method, in enum order");
}  // namespace detail

}  // namespace teach
