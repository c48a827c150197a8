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
// Generation grounds with a bounded view (ground_motion): frame t's offset is floor_offsets of
// frames t - lookback .. t + lookahead only (clipped at the ends), so a frame is final once
// `lookahead` frames after it exist. A session (generate/session.h) holds back exactly that many
// frames, and generate() uses the same rule, so the two agree bit for bit.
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
  // ground_motion's view of each frame. The rule decides by the length of runs (a stretch
  // without contact, or hovering, longer than a flight: max_flight_seconds), so a frame's view
  // must hold such a run from its start (a second and a half back) and see far enough ahead to
  // know whether it outlasts a flight, plus the smoothing radius (1 s + 6 frames). With less the
  // decision flips as the view moves and the body pops (13.5 cm with 15 frames ahead in the
  // hovering test). A live session holds back lookahead_frames (1.2 s at 30 fps).
  int lookback_frames = 45;
  int lookahead_frames = 36;
};

// The vertical offset (m) of every frame for joints (frames x 22, Z up) sampled at fps.
std::vector<double> floor_offsets(std::span<const Vec3> joints, double fps, const GroundingOptions& opt = {});

// The offsets of frames [from, to) of joints (frames x 22), each seen through its bounded view;
// frames past the end of `joints` are not there yet, so a caller that will append more passes
// to <= frames - lookahead_frames.
std::vector<double> bounded_floor_offsets(std::span<const Vec3> joints, int64_t from, int64_t to, double fps,
                                          const GroundingOptions& opt = {});

// Adds bounded_floor_offsets of every frame to the motion's root height, in place.
void ground_motion(body::Motion& m, double fps, const GroundingOptions& opt = {});

}  // namespace teach::generate
