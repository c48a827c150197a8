// `teach prepare`: builds a Dataset (data/dataset.h) from a BVH corpus with a labels table, or
// from BABEL annotations over AMASS files. Both give 30 fps motion on the SMPL body, texts,
// segments, TEACH pairs, a deterministic split by clip and the statistics of the training
// pairs' 135-D features.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "teach/body/retarget.h"
#include "teach/data/dataset.h"

namespace teach::prepare {

// How a BVH corpus is split into training and validation motion.
enum class SplitBy : int {
  clip,  // whole clips, by a hash of the clip name (mirrors stay with their base clip)
  time,  // the last val_percent of every clip's frames, so every text has held-out windows
};

// Where a BVH clip's training windows may start: anywhere (lengths drawn at random), or at the
// left foot's strikes (body/foot_strikes.h) wherever a strike lies within the length bounds, so
// that a text's windows begin at the same phase of its gait.
enum class WindowStart { any, left_foot_strike };

struct BvhCorpusOptions {
  // labels.tsv files (file, rig, text columns; each table's paths relative to its own folder).
  std::vector<std::filesystem::path> labels;
  std::filesystem::path rigs_dir;  // <rig>.json maps
  int val_percent = 15;
  SplitBy split = SplitBy::clip;
  // Also add every clip mirrored left/right (body::mirror_motion, "left" <-> "right" in its text).
  bool mirror = false;
  // Also add every clip's (and mirror's) training motion played at each of these speeds
  // (body::retime_motion: 1.1 is 10 % faster), same text; not its held-out part, so that the
  // held-out windows stay real.
  std::vector<double> speeds;
  // A BVH clip has one text: its pairs are consecutive windows of the clip, with window
  // lengths drawn (seeded by the clip name) between these bounds, in frames. Clips shorter than
  // three windows get windows down to half their length, never under SPEC's 15 frames.
  int window_min = 30, window_max = 90;
  WindowStart window_start = WindowStart::any;
  double max_bone_deg = 5, max_root_m = 0.03;  // clips worse than this are reported and skipped
  bool trim_tpose = true;                      // drop a clip's leading T-pose frames (body/tpose.h)
  body::RetargetOptions retarget;
};

// The shortest action of a training pair (SPEC §3.7).
inline constexpr int kMinActionFrames = 15;

// Cut points [c0, c1, ..., frames'] of consecutive windows over a clip of `frames` frames:
// lengths drawn from [lo, hi] by a generator seeded with `seed_name`, where hi = min(window_max,
// frames / 2) and lo = min(window_min, max(15, 2 hi / 3)); the last window takes the remainder
// when it is at least lo long. Fewer than three cuts (no pair) when frames < 30. With anchors
// (ascending frames), c0 is the first anchor below hi (else 0) and each next cut is drawn among
// the anchors that end a window of [lo, hi] frames, a random length only where none does; when
// that leaves no pair (fewer than three cuts), the cuts are those without anchors.
std::vector<int64_t> window_cuts(int64_t frames, const std::string& seed_name, int window_min, int window_max,
                                 std::span<const int64_t> anchors = {});

struct ClipReport {
  std::string name, rig;
  int64_t frames = 0;
  body::RetargetQuality quality;
  bool kept = false;
  std::string reason;        // why it was skipped
  int64_t tpose_frames = 0;  // leading T-pose frames dropped (at the clip's frame rate after resampling)
};

data::Dataset prepare_bvh_corpus(const BvhCorpusOptions& opt, std::vector<ClipReport>& report);

struct BabelAmassOptions {
  std::filesystem::path babel_train, babel_val;  // either may be empty
  std::filesystem::path amass_dir;
};

struct BabelReport {
  int64_t sequences = 0, with_frame_labels = 0, missing_amass = 0, clips = 0, pairs = 0;
};

data::Dataset prepare_babel_amass(const BabelAmassOptions& opt, BabelReport& report);

// Mean and std over every training pair's frames; written into ds.mean / ds.std.
void compute_statistics(data::Dataset& ds);

}  // namespace teach::prepare
