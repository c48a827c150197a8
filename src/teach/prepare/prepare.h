// `teach prepare`: builds a Dataset (data/dataset.h) from a BVH corpus with a labels table, or
// from BABEL annotations over AMASS files. Both give 30 fps motion on the SMPL body, texts,
// segments, TEACH pairs, a deterministic split by clip and the statistics of the training
// pairs' 135-D features.
#pragma once

#include <filesystem>
#include <functional>
#include <initializer_list>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "teach/data/dataset.h"
#include "teach/prepare/retarget.h"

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
  // Frame-level labels (teach label's segment table, docs/LABELS.md): a clip the table lists
  // gets a segment and window pairs per labelled range, and pairs of consecutive, differently
  // labelled ranges by BABEL's rules (SPEC §3), each side cut to window_min..window_max frames;
  // others keep their one text. Training pairs are then weighted by `balance`.
  std::filesystem::path segments;
  // Short events (turns, jumps, squats, raised arms, waves, kicks) are widened to at least this
  // many frames with their lead-in and settle, so that windows of the lengths users ask for exist.
  int64_t event_frames = 45;
  struct Balance {
    double stand_max_share = 0.15;  // of the draws whose second action is standing
    double min_share = 0.03;        // every primitive at least this (rare ones drawn more often)
  } balance;
  // Paraphrases (prepare/paraphrases.h) of the texts of the training pairs, into meta
  // "paraphrases" for the trainer's text augmentation; the held-out ones never.
  std::filesystem::path paraphrases;
  double max_bone_deg = 5, max_root_m = 0.03;  // clips worse than this are reported and skipped
  bool trim_tpose = true;                      // drop a clip's leading T-pose frames (body/tpose.h)
  prepare::RetargetOptions retarget;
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
  prepare::RetargetQuality quality;
  bool kept = false;
  std::string reason;        // why it was skipped
  int64_t tpose_frames = 0;  // leading T-pose frames dropped (at the clip's frame rate after resampling)
};

// A labelled range of frames, half-open.
struct LabelledRange {
  int64_t begin = 0, end = 0;
  std::string label;
  bool operator==(const LabelledRange&) const = default;
};

// Whether a label names an event (label.h primitives turn, turn around, jump, squat, raise arms,
// wave, kick): one whole action, never cut into windows of itself.
bool is_event_label(const std::string& label);

// Widens every event (label.h primitives turn, turn around, jump, squat, raise arms, wave, kick)
// shorter than min_frames to min_frames, half before and half after where it can, taking the
// frames from the neighbours that are not events (each keeps at least one frame); the ranges
// stay tiled.
std::vector<LabelledRange> widen_events(std::vector<LabelledRange> ranges, int64_t min_frames);

// A TSV table with a header row ('#' lines and empty lines skipped): its rows by column name.
// Refuses a table without one of the `required` columns, or a row with one of the `nonempty`
// empty, with a one-line error that starts with `what` and names the file and line.
using TsvRow = std::map<std::string, std::string>;
std::vector<TsvRow> read_tsv_rows(const std::filesystem::path& path, std::initializer_list<const char*> required,
                                  std::initializer_list<const char*> nonempty, const std::string& what);

// The clip name of a labels table's file: the path without a leading "bvh/" and ".bvh".
std::string clip_name_of(const std::string& file);

// A clip that is the mirror of another in the corpus (the DeepMimic long walks: file
// "<base>_mirror", text "<text> (mirrored)") keeps its base text (mirrored as the motion is) and
// is split with its base.
struct ClipIdentity {
  std::string text, split_key;
  bool is_mirror = false;
};
ClipIdentity identity_of(const std::string& name, const std::string& text);

// One clip of a BVH corpus as `teach prepare` and `teach label` read it: retargeted, resampled to
// 30 fps, its leading T-pose dropped.
struct CorpusClip {
  std::string name;                 // the file's path without "bvh/" and ".bvh"
  std::string file;                 // as the labels table gives it
  std::filesystem::path table_dir;  // the labels table's folder
  std::string rig, text;
  double fps = 30, source_fps = 0;  // the motion's, the file's
  int64_t first_frame = 0;          // of the resampled file: the T-pose frames dropped before it
  body::Motion motion;
  std::vector<Vec3> joints;  // frames x 22, FK of the motion
};

// Every row of the labels tables, retargeted and checked; `use` sees the clips that are kept,
// `report` gets every clip with its quality (and why it was dropped).
void for_each_corpus_clip(const BvhCorpusOptions& opt, std::vector<ClipReport>& report,
                          const std::function<void(const CorpusClip&)>& use);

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
