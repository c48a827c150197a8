// `teach prepare`: builds a Dataset (data/dataset.h) from a BVH corpus with a labels table, or
// from BABEL annotations over AMASS files. Both give 30 fps motion on the SMPL body, texts,
// segments, TEACH pairs, a deterministic split by clip and the statistics of the training
// pairs' 135-D features.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "teach/body/retarget.h"
#include "teach/data/dataset.h"

namespace teach::prepare {

struct BvhCorpusOptions {
  std::filesystem::path labels;    // labels.tsv: file, rig, fps, ..., text (paths relative to its folder)
  std::filesystem::path rigs_dir;  // <rig>.json maps
  int val_percent = 15;
  // A BVH clip has one text: its pairs are consecutive windows of the clip, with window
  // lengths drawn (seeded by the clip name) between these bounds, in frames.
  int window_min = 30, window_max = 90;
  double max_bone_deg = 5, max_root_m = 0.03;  // clips worse than this are reported and skipped
  body::RetargetOptions retarget;
};

struct ClipReport {
  std::string name, rig;
  int64_t frames = 0;
  body::RetargetQuality quality;
  bool kept = false;
  std::string reason;  // why it was skipped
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
