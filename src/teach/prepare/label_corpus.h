// `teach label` over a whole corpus: every clip segmented (prepare/label.h) and merged with its
// text, human labels taking the place of the segmenter's where a table gives them (the mocap6
// exercise segments), the per-clip segment table that `teach prepare --segments` reads, and the
// per-frame agreement of what trains with human labels (BABEL's, mocap6's, or one's own).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "teach/prepare/label.h"
#include "teach/prepare/prepare.h"

namespace teach::prepare {

// One row of the segment table: frames at 30 fps from the clip file's first frame (before the
// leading T-pose is dropped), half-open.
struct CorpusSegment {
  std::string clip, file;
  int64_t begin = 0, end = 0;
  std::string label;
  LabelSource source = LabelSource::segmenter;
  bool operator==(const CorpusSegment&) const = default;
};

// Human frame-level labels read from a TSV: columns file (or bvh_file), start_frame, end_frame
// (at the file's own frame rate) and text (or proc_label); an optional `level` column keeps
// "frame" rows, and "seq" rows label a whole clip that has no frame rows. Paths are relative to
// the table's folder, or to `corpus_root` when given, and name clips as the labels tables do.
struct HumanRow {
  std::string clip;
  int64_t start_frame = 0, end_frame = -1;  // end -1: to the clip's end (a "seq" row)
  std::string label;
};
std::map<std::string, std::vector<HumanRow>> read_human_labels(const std::filesystem::path& table);

// Per-frame agreement between human labels and ours, by primitive (label.h primitive_of).
// Human labels may overlap; a frame agrees when ours is any of them (label_corpus.cpp).
struct Agreement {
  std::map<std::pair<Primitive, Primitive>, int64_t> frames;  // (human, ours) -> frames
  std::map<Primitive, int64_t> human_frames;                  // of each human label
  int64_t clips = 0;
  double fps = 30;
};

struct LabelCorpusOptions {
  BvhCorpusOptions corpus;
  std::vector<std::filesystem::path> human;   // tables whose labels replace the segmenter's
  std::vector<std::filesystem::path> checks;  // tables only scored against (BABEL: never trains)
};

// Quantiles of a clip's signals (label.h MotionSignals), from which docs/LABELS.md derives the
// thresholds: by the clips' texts, what walking, running, standing, jumping ... measure.
struct ClipSignalSummary {
  std::string clip, text;
  double seconds = 0;
  double speed_p10 = 0, speed_p50 = 0, speed_p90 = 0;  // m/s
  double turn_rate_p99 = 0;                            // deg/s, absolute
  double pelvis_rise_max = 0, pelvis_drop_max = 0;     // m against standing height
  double airborne_max_seconds = 0;                     // longest stretch with both feet up
  double foot_max = 0;                                 // m, a foot's lowest point over the floor
  double wrist_over_head_max = 0;                      // m
};

struct LabelCorpusResult {
  std::vector<ClipSignalSummary> signals;  // every kept clip
  std::vector<CorpusSegment> segments;     // every kept clip, in table order
  std::vector<ClipReport> report;          // every clip, as teach prepare reports it
  // Per table given (human and checks), by its path: of the merged labels (what trains) and of
  // the segmenter alone (before the clip texts and human labels take over).
  std::map<std::string, Agreement> agreement, agreement_segmenter;
  std::map<std::string, ClipTextKind> kinds;  // per clip
};

LabelCorpusResult label_corpus(const LabelCorpusOptions& opt);

void write_signal_table(const std::filesystem::path& path, const std::vector<ClipSignalSummary>& rows);

// The segment table: a comment line, the header, one row per segment.
void write_segment_table(const std::filesystem::path& path, const std::vector<CorpusSegment>& segments);
std::vector<CorpusSegment> read_segment_table(const std::filesystem::path& path);

// The agreement as markdown: seconds of human labels per primitive, precision / recall per
// primitive, and the confusion table (rows human, columns ours; seconds).
std::string agreement_markdown(const Agreement& a);

}  // namespace teach::prepare
