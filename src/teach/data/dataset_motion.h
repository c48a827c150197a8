// Motion and features of a prepared dataset's clips and pairs, shared by training (which turns
// them into batches), evaluation (ground truth) and `teach prepare` (the statistics).
#pragma once

#include <cstdint>
#include <vector>

#include "teach/body/motion.h"
#include "teach/data/dataset.h"

namespace teach::data {

// Frames [begin, end) of a clip, in double precision.
body::Motion clip_motion(const Dataset& ds, int32_t clip, int64_t begin, int64_t end);
// Unnormalized features (frames x 135) of a whole pair, canonicalized on its first frame
// (DEFINITIONS §3.8).
std::vector<double> pair_features(const Dataset& ds, const DatasetPair& pair);

}  // namespace teach::data
