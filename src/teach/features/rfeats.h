// TEACH's 135-D motion features ("rfeats", DEFINITIONS §2):
//   [root_height (1), canonical xy velocity (2), rot6d of 22 joints (132)]
// computed in the AMASS world (Z up) at 30 fps, in double precision. A feature sequence is
// frames x 135 numbers, row-major.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "teach/body/motion.h"
#include "teach/core/enums.h"

namespace teach::features {

inline constexpr int kFeatureDim = 135;

using body::Motion;

// Forward transform (unnormalized). With `canonicalize`, the motion is turned about the
// vertical so that its first frame faces the canonical heading (see canonical_turn).
std::vector<double> motion_to_features(const Motion& m, bool canonicalize = true);
// The same in the frame `facing` picks; `first_action` = the frames of the motion's first
// action, whose travel Facing::travel measures.
std::vector<double> motion_to_features(const Motion& m, Facing facing, int64_t first_action);

// Inverse transform of unnormalized features (frames x 135): trajectory = cumsum(velocity)
// started at 0, height from the feature, rotations by Gram-Schmidt. The root stays in the
// canonical frame.
Motion features_to_motion(std::span<const double> feats);
// The same in parts: the running sum of the root velocities carries from one part to the next,
// so appending the parts one by one gives exactly the frames of features_to_motion of them all.
struct RootIntegral {
  double x = 0, y = 0, x0 = 0, y0 = 0;
  bool started = false;
};
void append_features_to_motion(std::span<const double> feats, Motion& m, RootIntegral& r);

// The turn R = Rz(aa_z(G0 of frame 0) + pi/2) of the released code. The axis-angle z is an
// approximation of the heading that the released code makes.
Mat3 canonical_turn(const Motion& m);

// Facing::travel's turn: R = Rz(angle of d + pi), d = the net ground displacement over the
// first min(first_action, 60) frames, which puts d on -x, where forward walking lands under
// canonical_turn. A text's pairs then travel one way in the canonical frame, so the mean
// velocity a decoder regresses to keeps their speed (models/README.md, "Why it
// under-travels"). Under 0.1 m/s of net travel the direction is noise: canonical_turn.
Mat3 travel_turn(const Motion& m, int64_t first_action);
// The angle of travel_turn's rotation for frames [begin, end) (begin < end): the net
// displacement over the first min(end - begin, 60) of them; under 0.1 m/s the released heading
// of frame max(begin - 1, 0), the last frame before them. travel_turn(m, n) turns by
// travel_angle(m, 0, n).
double travel_angle(const Motion& m, int64_t begin, int64_t end);
// The angle of the turn `facing` picks for a motion whose first action lasts `first_action`.
double facing_angle(const Motion& m, Facing facing, int64_t first_action);

// Re-expresses unnormalized features (frames x 135) in the frame turned by `angle` about the
// vertical from theirs: what canonicalize(m, rotation_z(angle)) does to the root velocity and
// orientation (height and body joints do not depend on the turn). Rotations about z mix only the
// first two rows of the root's matrix, so the rot6d turns exactly, without re-orthonormalizing.
void turn_features(std::span<double> feats, double angle);

// ActionFrame::travel at generation: the angle, in the frame of `feats` (the previous action's
// unnormalized features, frames x 135), of the frame its next action is decoded in: the
// direction of its net travel over its last min(frames, 15) frames, where it moves at 0.1 m/s or
// more, else its last frame's released heading (as travel_angle falls back to).
double next_action_angle(std::span<const double> feats);

// What features_to_motion(motion_to_features(m)) reproduces: G0 <- R^T G0,
// trajectory <- R2^T (xy - xy[0]), height unchanged.
Motion canonicalize(const Motion& m);
Motion canonicalize(const Motion& m, const Mat3& turn);

// The 135 dimension names ("root_height(transl_z)", "vel_x(transl,canonical)", ...,
// "right_wrist.R[1][2]"), as in the released statistics file.
const std::vector<std::string>& feature_names();

}  // namespace teach::features
