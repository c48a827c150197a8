// BABEL annotation files (the TEACH form of BABEL v2.1: one JSON object keyed by babel_sid)
// and the extraction of TEACH action pairs from their frame labels (DEFINITIONS §3).
//
// Where DEFINITIONS §3 leaves room, the released TEACH code (athn-nik/teach,
// teach/data/babel.py) decides; each such choice is noted where it applies.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

namespace teach::data {

inline constexpr int kBabelFps = 30;

// One BABEL label. In `frame_ann` start_t/end_t are always set (the parser requires them);
// in `seq_ann` they are usually absent. `act_cat` is empty where the file has null.
struct BabelLabel {
  std::string proc_label;
  std::string raw_label;  // empty where the file has null or nothing
  std::vector<std::string> act_cat;
  std::optional<double> start_t;  // seconds
  std::optional<double> end_t;
};

struct BabelSequence {
  std::string sid;     // babel_sid as decimal text, the key of the sequence in the file
  std::string feat_p;  // AMASS file, relative to the AMASS root
  double dur = 0;      // seconds
  std::optional<std::vector<BabelLabel>> seq_ann;
  std::optional<std::vector<BabelLabel>> frame_ann;  // nullopt where the file has null
};

struct BabelFile {
  std::vector<BabelSequence> sequences;           // in file order
  std::unordered_map<std::string, size_t> index;  // sid -> position in `sequences`

  const BabelSequence* find(const std::string& sid) const;
};

// Parses and validates a BABEL json. Throws teach::Error with a one-line message naming
// `name_for_errors`, the sequence and the field. Unknown keys are ignored; null is accepted
// for seq_ann, frame_ann, raw_label and act_cat, as the real files have.
BabelFile parse_babel(const std::string& json_text, const std::string& name_for_errors);
BabelFile load_babel(const std::filesystem::path& path);

// Step 1 of DEFINITIONS §3, one frame-labelled segment: start = int(start_t * 30),
// end = min(int(end_t * 30), seqlen), truncating as Python's int() does.
struct BabelSegment {
  int64_t start = 0;
  int64_t end = 0;
  std::string text;  // proc_label, verbatim
};

// Step 1 for every frame label of `seq` (none when frame_ann is null), sorted by
// (start, end, file order).
std::vector<BabelSegment> frame_segments(const BabelSequence& seq, int64_t seqlen);

// Step 2: the labels dropped before pairing, compared verbatim (the released code's
// spelling fixes are not applied; "tposes" for instance stays).
bool is_pose_label(const std::string& text);

// Half-open frame range [begin, end).
struct FrameRange {
  int64_t begin = 0;
  int64_t end = 0;
  int64_t length() const { return end - begin; }
  bool operator==(const FrameRange&) const = default;
};

// One TEACH pair. a, transition and b tile `total()` in this order: a.end == transition.begin,
// transition.end == b.begin. The transition is empty unless the pair came from a
// non-overlapping (a, transition, b) triplet. A deep overlap can leave b with end < begin
// (the released split point passes b's end); such a pair fails every length limit.
struct BabelPair {
  std::string sid;
  std::string text_a;  // proc_label of the first action
  std::string text_b;  // proc_label of the second action
  FrameRange a;
  FrameRange transition;
  FrameRange b;
  bool from_transition = false;  // built from an explicit `transition` segment (step 4)

  FrameRange total() const { return {a.begin, b.end}; }
  // Step 7: the transition belongs to the second action.
  int64_t length_b_with_transition() const { return b.end - transition.begin; }
  bool operator==(const BabelPair&) const = default;
};

// Steps 2-6 for one sequence of `seqlen` frames: pairs in the order they are first found
// (segments in sorted order; for each, its before-pairs then its after-pairs), de-duplicated
// on their frame ranges. Segments with identical ranges count as one, labelled with the
// last of them in (start, end, file order) order, as the released code's dict does.
std::vector<BabelPair> sequence_pairs(const BabelSequence& seq, int64_t seqlen);
// Steps 2-6 on segments already in frames (step 1 done: any order; stably sorted by (start,
// end) here), e.g. the frame-level labels of a BVH corpus (teach label); `sid` names the
// sequence in errors and in the pairs.
std::vector<BabelPair> segment_pairs(const std::string& sid, std::vector<BabelSegment> segments);

// Step 7: both sides (A, and B with its transition) must have min..max frames, inclusive.
struct LengthLimits {
  int64_t min_frames = 0;
  int64_t max_frames = 0;
};
inline constexpr LengthLimits kTrainLimits{15, 750};
inline constexpr LengthLimits kEvalLimits{15, 100000};
bool accepted(const BabelPair& pair, const LengthLimits& limits);

// Frame count of a sequence at 30 fps (later: from its AMASS file); nullopt means unknown,
// and int(dur * 30) is used instead.
using SequenceLengthFn = std::function<std::optional<int64_t>(const BabelSequence&)>;

struct BabelPairStats {
  int64_t sequences = 0;                    // sequences in the file
  int64_t sequences_with_frame_labels = 0;  // frame_ann not null: the only ones paired
  int64_t sequences_length_from_dur = 0;    // of those, length from int(dur * 30)
  int64_t segments = 0;                     // frame labels kept after step 2 (identical ranges
                                            // counted separately)
  int64_t segments_dropped_pose = 0;        // frame labels dropped in step 2
  int64_t pairs_found = 0;                  // after de-duplication, before any length limit
  int64_t pairs_from_transition = 0;        // of pairs_found, from an explicit transition
  int64_t pairs_eval = 0;                   // of pairs_found, accepted with kEvalLimits
  int64_t pairs_train = 0;                  // of pairs_found, accepted with kTrainLimits
};

struct BabelPairSet {
  std::vector<BabelPair> pairs;  // every pair found, file order; filter with accepted()
  BabelPairStats stats;
};

// All pairs of all sequences with frame labels. `seqlen` may be empty (every length from
// dur); it is asked only about sequences with frame labels. A negative length is an error.
BabelPairSet babel_pairs(const BabelFile& file, const SequenceLengthFn& seqlen = {});

// The stats as one JSON object; the keys are the field names above (what
// tests/ref/babel_pairs.py prints and `teach babel-pairs` reports).
nlohmann::json stats_to_json(const BabelPairStats& stats);

}  // namespace teach::data
