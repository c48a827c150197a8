// Left/right mirroring of a motion on the SMPL body (issue 19: the mirroring augmentation).
//
// The mirror reflects the world across the plane x = 0 (W = diag(-1, 1, 1), teach's Z-up world)
// and the body across its sagittal plane (M = diag(-1, 1, 1) in SMPL's body frame, +X the
// subject's left), and swaps the sides' joints:
//   root orientation   R'  = W R M
//   local rotation     R'_j = M R_{mirror(j)} M        (the left hip's rotation drives the right hip)
//   translation        trans' = W (trans + off0) - off0
// so that every joint's global orientation is G'_j = W G_{mirror(j)} M, and the mirrored pelvis
// is W times the original pelvis: FK places the pelvis at trans + off0, the rest offset not
// rotated by the root (skeleton.h), so p'_0 = trans' + off0 = W p_0. The other joints are W times
// their mirror partners up to the asymmetry of SMPL's rest offsets (offset(left) is not exactly
// M offset(right)): each offset on a joint's chain adds at most |M off_k - off_mirror(k)| of error.
//
// Every step is a sign flip, a swap or, for the translation, a sum, so mirroring twice gives the
// rotations back bit for bit and the translation up to float rounding.
#pragma once

#include <array>
#include <string_view>

#include "teach/body/motion.h"
#include "teach/body/skeleton.h"
#include "teach/core/mat3.h"

namespace teach::body {

namespace detail {
// The joint named like `j` with "left_" and "right_" exchanged; j itself when its name has
// neither prefix (pelvis, spine, neck, head); -1 when the partner is missing.
constexpr int mirror_joint_of(int j) {
  constexpr std::string_view kLeft = "left_", kRight = "right_";
  const std::string_view name = kJointNames[j];
  std::string_view from, to;
  if (name.starts_with(kLeft)) {
    from = kLeft;
    to = kRight;
  } else if (name.starts_with(kRight)) {
    from = kRight;
    to = kLeft;
  } else {
    return j;
  }
  const std::string_view part = name.substr(from.size());
  for (int k = 0; k < kNumJoints; ++k)
    if (kJointNames[k].starts_with(to) && kJointNames[k].substr(to.size()) == part) return k;
  return -1;
}

constexpr std::array<int, kNumJoints> make_mirror_joints() {
  std::array<int, kNumJoints> m{};
  for (int j = 0; j < kNumJoints; ++j) m[j] = mirror_joint_of(j);
  return m;
}
}  // namespace detail

// kMirrorJoints[j]: the joint on the other side (left_hip <-> right_hip, ...), j for the joints
// on the body's midline. Derived from kJointNames.
inline constexpr std::array<int, kNumJoints> kMirrorJoints = detail::make_mirror_joints();

static_assert([] {
  for (int j = 0; j < kNumJoints; ++j) {
    const int m = kMirrorJoints[j];
    if (m < 0 || kMirrorJoints[m] != j) return false;  // every joint has a partner; an involution
    // The skeleton is symmetric in its topology: a joint's parent mirrors to its partner's parent.
    if (j > 0 && kMirrorJoints[kParents[j]] != kParents[m]) return false;
  }
  return kMirrorJoints[0] == 0;
}());

// M R M with M = diag(-1, 1, 1): the rotation mirrored across the body's sagittal plane
// (the entries that mix x with y or z change sign).
Mat3 mirror_rotation(const Mat3& R);

// The motion mirrored left/right (above). Throws teach::Error when rots does not hold 22
// rotations per frame.
Motion mirror_motion(const Motion& m);

}  // namespace teach::body
