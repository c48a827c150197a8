// Motion and features of a prepared dataset's clips and pairs, shared by training (which turns
// them into batches), evaluation (ground truth) and `teach prepare` (the statistics).
#pragma once

#include <cstdint>
#include <vector>

#include "teach/body/motion.h"
#include "teach/data/dataset.h"
#include "teach/features/normalization.h"
#include "teach/features/rfeats.h"

namespace teach::data {

// Frames [begin, end) of a clip, in double precision.
body::Motion clip_motion(const Dataset& ds, int32_t clip, int64_t begin, int64_t end);
// Unnormalized features (frames x 135) of a whole pair, canonicalized on its first frame
// (DEFINITIONS §3.8), or on its first action's travel (Facing::travel). With
// ActionFrame::travel the second action's frames (from t_begin) are in its own direction of
// travel, turned by `turn_1` (radians) from the first's frame.
struct PairFeatures {
  std::vector<double> feats;
  double turn_1 = 0;
};
PairFeatures pair_features(const Dataset& ds, const DatasetPair& pair, Facing facing = Facing::heading,
                           ActionFrame frame = ActionFrame::shared);

// Per-dimension statistics of the training pairs' features (of every pair where none is for
// training), the model file's normalization.
features::Normalizer pair_statistics(const Dataset& ds, Facing facing = Facing::heading,
                                     ActionFrame frame = ActionFrame::shared);

}  // namespace teach::data
