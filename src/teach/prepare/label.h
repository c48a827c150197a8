// Frame-level action labels for a motion-capture corpus (`teach label`, docs/LABELS.md): a
// kinematic segmenter over the retargeted SMPL motion marks primitive actions with BABEL's
// vocabulary (stand, walk, run, turns, jump, squat, raised arms, wave, kick, transition), and
// a merge rule combines them with the clip's own text. The thresholds live in one table
// (kLabelThresholds), derived from the real motion (docs/LABELS.md says how), never fitted to
// BABEL's labels.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "teach/core/mat3.h"

namespace teach::prepare {

// The primitive actions, each one word family of BABEL's vocabulary. `other` is a segment that
// keeps its clip's own text (a dance, a kata); `transition` what lies between two actions.
enum class Primitive {
  stand,
  walk,
  walk_backwards,
  sidestep,
  run,
  turn,
  turn_around,
  jump,
  squat,
  raise_arms,
  wave,
  kick,
  transition,
  other,
};
std::string_view to_string(Primitive p);

// The segmenter's thresholds (docs/LABELS.md: what each is and where it comes from).
struct LabelThresholds {
  double smooth_seconds = 0.33;       // box filter over the root path and the heading
  double stand_speed = 0.3;           // m/s: slower is standing (when nothing else happens)
  double run_speed = 2.0;             // m/s: faster is running
  double backwards_deg = 135;         // travel this far from the facing is walking backwards
  double sideways_deg = 50;           // ... between this and backwards_deg, a sidestep
  double turn_rate_deg = 45;          // deg/s: a turn is a stretch turning at least this fast
  double turn_min_deg = 60;           // ... and turning this much in all
  double turn_around_deg = 135;       // ... this much or more is a turn around
  double turn_hold_seconds = 0.5;     // ... measured between the facing held this long before and after
  double turn_in_place_speed = 0.5;   // m/s: a turn slower than this is in place
  double airborne_m = 0.06;           // both feet this far above their contact height: in the air
  double jump_min_seconds = 0.2;      // in the air this long is a jump (a running stride is ~0.1 s)
  double jump_rise_m = 0.05;          // ... with the pelvis this far above standing height
  double jump_forward_m = 0.3;        // horizontal travel in the air that makes it a jump forward
  double event_margin_seconds = 0.3;  // a jump, kick or squat segment reaches this far either side
  double squat_drop_m = 0.25;         // pelvis this far under standing height: a squat
  double squat_edge_m = 0.12;         // ... whose segment spans the frames under this drop
  double kick_height_m = 0.4;         // a foot's lowest point this high above the floor: a kick
  double kick_shin_drop_m = 0.15;     // ... with its ankle at most this far under its knee
  double arm_over_head_m = 0.0;       // a wrist this far above the head is a raised arm
  double wave_over_shoulder_m = 0.1;  // a wrist this far above its shoulder may wave
  int wave_min_swings = 3;            // ... when its sideways velocity changes sign this often
  double wave_min_speed = 0.3;        // ... at this speed (m/s) on either side
  double min_action_seconds = 0.5;    // shorter runs of stand / walk / run become transition
  double min_event_seconds = 0.2;     // shorter runs of the other primitives become transition
  double gap_fill_seconds = 0.33;     // a shorter transition between two equal labels joins them
};
inline constexpr LabelThresholds kLabelThresholds{};

// A labelled range of a motion's frames, half-open.
struct LabelSegment {
  int64_t begin = 0, end = 0;
  Primitive primitive = Primitive::transition;
  std::string label;  // the text: "walk", "turn left while walking", "jump forward", ...
  bool operator==(const LabelSegment&) const = default;
};

// Per-frame signals the segmenter reads (exposed for tests and `teach label --signals`).
struct MotionSignals {
  std::vector<double> speed;                  // m/s, horizontal root speed (smoothed path)
  std::vector<double> heading_deg;            // facing, unwrapped (counter-clockwise from above is positive)
  std::vector<double> turn_rate;              // deg/s
  std::vector<double> travel_deg;             // direction of travel relative to the facing (0 forward, +90 left)
  std::vector<double> pelvis_drop;            // m under the clip's standing pelvis height (negative: above)
  std::vector<double> foot_height;            // m, the lower foot's lowest point above its contact height
  std::vector<double> left_foot, right_foot;  // m, each foot's lowest point above the floor
  std::vector<double> left_wrist_over_head, right_wrist_over_head;  // m
  double floor = 0, stand_pelvis = 0, contact_height = 0;
};

// joints: frames x 22 (Z up, metres) at fps.
MotionSignals motion_signals(std::span<const Vec3> joints, double fps, const LabelThresholds& th = kLabelThresholds);

// The primitive segments of a motion: tiling [0, frames), adjacent segments differ in label.
std::vector<LabelSegment> segment_motion(std::span<const Vec3> joints, double fps,
                                         const LabelThresholds& th = kLabelThresholds);

// How a clip's own text combines with the segmenter (docs/LABELS.md, "Merge rule").
enum class ClipTextKind {
  actions,   // a list of primitive actions ("walk, 90-degree left turn", "Start Walk Stop"): the
             // segmenter's labels stand
  specific,  // it says more than the primitives ("karate kata", "zombie walk", "dance"): its text
             // stays, except for standing of at least a second where the clip begins or ends
};
ClipTextKind classify_clip_text(const std::string& text);

// Where a merged segment's label came from.
enum class LabelSource { segmenter, clip_text, human };
std::string_view to_string(LabelSource s);

struct MergedSegment {
  int64_t begin = 0, end = 0;
  std::string label;
  LabelSource source = LabelSource::segmenter;
};

// The merge rule: the segments of a clip of `frames` frames with text `clip_text`.
std::vector<MergedSegment> merge_with_clip_text(const std::vector<LabelSegment>& segments, int64_t frames,
                                                const std::string& clip_text, double fps);

// The primitive a label text names (the segmenter's labels and the spellings of BABEL and
// mocap6 for the same actions; "turn left while walking" -> turn), or `other` for any other
// text (a clip's own). Used to score against human labels and to balance training.
Primitive primitive_of(const std::string& label);

}  // namespace teach::prepare
