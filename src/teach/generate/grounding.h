// Foot grounding: a post-process that puts the body back on the floor (z = 0) where it touches
// it. A decoder trained with a per-feature reconstruction loss gets the root height right only
// on average, so generated bodies sink into the floor or hover above it by a few centimetres.
//
// Per frame, the lowest of the 22 joints (a foot while standing or walking, a knee or hand
// when kneeling or crawling) is the body's support candidate. Contact phases are runs of at
// least min_contact_frames frames in which that joint moves slower than contact_speed and is
// within contact_margin of the lowest height seen in the surrounding second (so the slow top of
// a jump is not mistaken for a stance): there the vertical offset is the one that puts it at
// height 0. Between contact phases (a jump, a flip) the offset is interpolated linearly, so
// flight keeps its height over the floor; before the first and after the last phase it is
// held. A stretch without contact that lasts longer than max_flight_seconds cannot be a flight:
// there each frame's offset puts the lowest point of the surrounding max_flight_seconds on the
// floor (hops in quick succession keep their height). The offsets are smoothed (Gaussian), and
// wherever the result still hovers more than float_height for longer than that, the lowest joint
// is put on the floor and the offsets smoothed again. A sequence of at
// most that length without any contact phase is shifted once so that its lowest point touches
// the floor. Every smoothed offset is raised wherever a joint would still be below the floor: the
// result never penetrates, and only the root translation's height changes.
//
// Generation grounds with a bounded view (ground_motion): the offsets of frames [c C, (c + 1) C)
// (chunk c of C = chunk_frames) are floor_offsets of frames c C - lookback .. (c + 1) C +
// lookahead only (clipped at the ends), so a chunk is final once `lookahead` frames follow it. A
// session (generate/session.h) returns whole final chunks, and generate() uses the same rule, so
// the two agree bit for bit.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "teach/body/motion.h"
#include "teach/core/mat3.h"

namespace teach::generate {

struct GroundingOptions {
  double contact_speed = 0.6;    // m/s of the lowest joint in a contact phase (a stance foot: ~0)
  int min_contact_frames = 3;    // a shorter slow run is not contact
  double contact_margin = 0.05;  // m above the lowest height within +-window_seconds
  double window_seconds = 1.0;
  double max_flight_seconds = 1.0;
  double float_height = 0.02;  // m: higher than this for longer than a flight is floating
  double smooth_sigma = 2.0;   // frames
  // ground_motion's view: the frames are grounded in chunks of chunk_frames, each seeing
  // lookback_frames before it and lookahead_frames after it. The rule decides by the length of
  // runs (no contact, or hovering, for longer than a flight; a decoder's sudden drop of the root),
  // so a view must hold such a run whole: with 45 back and 36 ahead the decisions flipped as the
  // view moved and bodies popped (0.75 m for 0.4 s at the end of a squat on the prompt board);
  // chunks with 90 and 60 give the whole-motion rule's result on all 80 board motions. A live
  // session holds back 60 to 69 frames (2-2.3 s at 30 fps); chunks keep the cost of the views
  // near a tenth of one view per frame.
  int lookback_frames = 90;
  int lookahead_frames = 60;
  int chunk_frames = 10;
};

// The vertical offset (m) of every frame for joints (frames x 22, Z up) sampled at fps.
std::vector<double> floor_offsets(std::span<const Vec3> joints, double fps, const GroundingOptions& opt = {});

// The offsets of frames [from, to) (frame numbers of the whole motion) of joints (frames x 22)
// that hold frames first.. of it, each chunk seen through its bounded view: the view must lie in
// what joints hold, and frames after them are not there yet, so a caller that will append more
// passes a `to` of final_frames().
std::vector<double> bounded_floor_offsets(std::span<const Vec3> joints, int64_t first, int64_t from, int64_t to,
                                          double fps, const GroundingOptions& opt = {});
// How many of a motion's first `frames` frames are final while more may follow: whole chunks with
// lookahead_frames after them.
int64_t final_frames(int64_t frames, const GroundingOptions& opt = {});

// Adds bounded_floor_offsets of every frame to the motion's root height, in place.
void ground_motion(body::Motion& m, double fps, const GroundingOptions& opt = {});

}  // namespace teach::generate
