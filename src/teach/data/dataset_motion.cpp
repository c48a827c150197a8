#include "teach/data/dataset_motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>

#include "teach/core/error.h"
#include "teach/features/rfeats.h"
#include "teach/geometry/rotation.h"

namespace teach::data {

body::Motion clip_motion(const Dataset& ds, int32_t clip, int64_t begin, int64_t end) {
  if (clip < 0 || clip >= int32_t(ds.clips.size())) throw Error("dataset: clip index out of range");
  const auto& c = ds.clips[clip];
  if (begin < 0 || end > c.frames || begin >= end) throw Error("dataset: frame range outside clip " + c.name);
  const int64_t T = end - begin;
  std::vector<float> rot(size_t(T * body::kNumJoints * 6)), trans(size_t(T * 3));
  ds.read_frames(c.start + begin, T, rot.data(), trans.data());
  body::Motion m;
  m.rots.resize(size_t(T * body::kNumJoints));
  m.trans.resize(static_cast<size_t>(T));
  for (int64_t t = 0; t < T; ++t) {
    for (int j = 0; j < body::kNumJoints; ++j)
      m.rots[size_t(t * body::kNumJoints + j)] =
          geometry::rot6d_to_matrix(&rot[size_t((t * body::kNumJoints + j) * 6)]);
    const float* tr = &trans[size_t(t * 3)];
    m.trans[size_t(t)] = {tr[0], tr[1], tr[2]};
  }
  return m;
}

PairFeatures pair_features(const Dataset& ds, const DatasetPair& p, Facing facing, ActionFrame frame) {
  const auto m = clip_motion(ds, p.clip, p.a_begin, p.b_end);
  const int64_t first = p.t_begin - p.a_begin;
  const double angle = features::facing_angle(m, facing, first);
  PairFeatures out{features::motion_to_features(features::canonicalize(m, geometry::rotation_z(angle)), false)};
  if (frame == ActionFrame::travel && first < m.frames()) {
    out.turn_1 = std::remainder(features::travel_angle(m, first, m.frames()) - angle, 2 * std::numbers::pi);
    features::turn_features(std::span(out.feats).subspan(size_t(first * features::kFeatureDim)), out.turn_1);
  }
  return out;
}

features::Normalizer pair_statistics(const Dataset& ds, Facing facing, ActionFrame frame) {
  const bool any_train =
      std::any_of(ds.pairs.begin(), ds.pairs.end(), [&](const auto& p) { return !ds.clips[p.clip].val; });
  if (ds.pairs.empty()) throw Error("dataset: no pairs to compute feature statistics from");
  // Featurized pair by pair (twice) rather than held: a large corpus's features outgrow memory.
  return features::Normalizer::compute_streaming([&](const features::Normalizer::ClipVisitor& visit) {
    for (const auto& p : ds.pairs)
      if (!any_train || !ds.clips[p.clip].val)
        visit(pair_features(ds, p, facing, frame).feats);  // val-only data: stats from it
  });
}

}  // namespace teach::data
