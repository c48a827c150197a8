// The behaviour suite (`teach eval --behaviour`, docs/BEHAVIOUR.md): fixed prompts and
// compositions, each scored by one kinematic check with an absolute threshold (stand travels
// < 0.2 m in 3 s, turn around turns >= 135 degrees, jump lifts the pelvis >= 0.15 m, ...), as a
// pass rate over seeds; beside it the same check on the real segments of the label the prompt
// names (the ceiling), the prompt said with a held-out paraphrase, the decoded mean, and how
// much the samples move and jerk against those real segments.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/data/dataset.h"
#include "teach/generate/generator.h"
#include "teach/teach.hpp"

namespace teach::eval {

enum class Check {
  stands_still,      // travels < 0.2 m (the root's farthest point from its start, ground plane)
  walks,             // travels >= 1.5 m
  runs,              // mean root speed >= 2.0 m/s
  walks_backwards,   // travels >= 0.75 m against the facing it starts with
  turns_around,      // facing changes by >= 135 degrees either way
  turns_left,        // facing changes by >= 60 degrees to the left (counter-clockwise from above)
  turns_right,       // ... to the right
  jumps,             // pelvis rises >= 0.15 m over its first frame
  kicks,             // a foot's lowest point rises >= 0.4 m over the motion's floor
  squats,            // pelvis drops >= 0.25 m under its first frame
  raises_both_arms,  // both wrists over the head in >= 5 frames
  raises_right_arm,  // the right wrist over the head in >= 5 frames
  waves_right,       // the right wrist >= 0.1 m over its shoulder, swinging sideways >= 3 times
  slows_down,        // 2 actions: the second's last 2 s move at most 40 % as fast as the first
  comes_back,        // 3 actions: the third travels against the first (cosine < -0.5)
  stands_then_jumps  // 2 actions: the first stands still, the second's pelvis rises >= 0.15 m
};

struct BehaviourCase {
  std::string name;                    // what the row is called
  std::vector<teach::Action> actions;  // the prompts, frames at 30 fps
  Check check;
  // The labels of the real segments this checks against (label.h texts),
  // per action; and the label whose held-out paraphrase replaces the tested action's prompt.
  std::vector<std::vector<std::string>> real_labels;
  std::string paraphrase_label;
  size_t tested_action = 0;  // which action the paraphrase replaces
};

// The committed suite (docs/BEHAVIOUR.md lists it).
const std::vector<BehaviourCase>& behaviour_suite();

struct CheckValue {
  bool pass = false;
  double value = 0;  // what was measured (m, m/s, degrees, frames, ratio)
};
// joints_zup: frames x 22 x 3; lengths: frames per action (one for single actions).
CheckValue run_check(Check c, const std::vector<double>& joints_zup, const std::vector<int64_t>& lengths);

struct BehaviourOptions {
  int64_t seeds = 5;                  // samples per case (seed 2,000,000 + 100 case + s)
  bool ground = true;                 // as teach generate
  std::filesystem::path paraphrases;  // the table with the held-out paraphrases ("" : no column)
};

struct CaseResult {
  std::string name, prompt, heldout_prompt;
  int64_t passed = 0, seeds = 0;  // sampled
  bool mean_passed = false;       // the decoded mean (--mean)
  int64_t heldout_passed = 0, heldout_seeds = 0;
  int64_t real_passed = 0, real_count = 0;     // the real segments (ceiling)
  double value = 0, real_value = 0;            // median over samples / over real segments
  double amplitude_ratio = 0, jerk_ratio = 0;  // samples' mean over the real segments' (0: no real)
  int64_t tilted = 0;  // sampled seeds whose torso leans over kMaxTorsoTiltDeg at some frame (falls over)
};
// No action of the suite bends the torso this far from vertical (pelvis to neck); a sample that
// does has fallen over (added after v6c_5000 bent flat at the start of a walk after a turn).
inline constexpr double kMaxTorsoTiltDeg = 60;
// The largest torso tilt from vertical over the frames, degrees (joints_zup: frames x 22 x 3).
double max_torso_tilt_deg(const std::vector<double>& joints_zup);

struct BehaviourReport {
  std::string label;
  std::vector<CaseResult> cases;
  nlohmann::json to_json() const;
};

BehaviourReport evaluate_behaviour(const std::string& label, const generate::Generator& gen, const data::Dataset* real,
                                   const BehaviourOptions& opt);

// The suite's table for several models side by side, and a summary per model: cases passed by
// at least 3 of 5 seeds among those whose real segments pass, the median movement and jerk.
std::string behaviour_markdown(const std::vector<BehaviourReport>& reports);

}  // namespace teach::eval
