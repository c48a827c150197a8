// Foot strikes: the frames where a foot comes down and stays. Windows cut at the left foot's
// strikes start at the same phase of a gait cycle, so the mean motion of a text's windows keeps
// its steps instead of averaging them away (teach prepare --window-start left-foot-strike).
//
// A frame is in contact when the foot joint moves slower than contact_speed and is within
// contact_margin of its lowest height over the surrounding window_seconds on either side
// (body/contact.h, the test foot grounding applies to the lowest joint). A
// strike is the first frame of a contact run of at least min_contact_frames that follows at
// least min_swing_frames frames out of contact: a foot resting from the first frame has no
// strike, nor one that only shuffles.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "teach/core/mat3.h"

namespace teach::body {

struct StrikeOptions {
  double contact_speed = 0.5;    // m/s
  double contact_margin = 0.04;  // m above the lowest height within +-window_seconds
  double window_seconds = 1.0;
  int min_contact_frames = 3;
  int min_swing_frames = 4;
};

// The strike frames of joint `foot` of joints (frames x 22, Z up) sampled at fps, ascending.
std::vector<int64_t> foot_strikes(std::span<const Vec3> joints, int foot, double fps, const StrikeOptions& opt = {});

}  // namespace teach::body
