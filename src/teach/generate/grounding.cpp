#include "teach/generate/grounding.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "teach/body/contact.h"
#include "teach/body/fk.h"
#include "teach/core/error.h"

namespace teach::generate {

using body::kNumJoints;

std::vector<double> floor_offsets(std::span<const Vec3> joints, double fps, const GroundingOptions& opt) {
  if (joints.size() % kNumJoints) throw Error("grounding: joints must be frames x 22");
  const int64_t T = int64_t(joints.size() / kNumJoints);
  if (T == 0) return {};
  auto at = [&](int64_t t, int j) -> const Vec3& { return joints[size_t(t * kNumJoints + j)]; };
  std::vector<int> low(static_cast<size_t>(T));
  std::vector<double> height(static_cast<size_t>(T));
  for (int64_t t = 0; t < T; ++t) {
    int best = 0;
    for (int j = 1; j < kNumJoints; ++j)
      if (at(t, j).z < at(t, best).z) best = j;
    low[t] = best, height[t] = at(t, best).z;
  }
  // The lowest joint's speed (central differences of that same joint; a lone frame has none, so
  // it is never slow). Slow frames near the local floor are contact candidates.
  std::vector<double> speed(static_cast<size_t>(T), std::numeric_limits<double>::infinity());
  for (int64_t t = 0; t < T && T > 1; ++t) {
    const int64_t a = std::max<int64_t>(0, t - 1), b = std::min<int64_t>(T - 1, t + 1);
    const Vec3 d = at(b, low[t]) - at(a, low[t]);
    speed[t] = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z) * fps / double(b - a);
  }
  const auto slow =
      body::slow_near_floor(speed, height, fps, {opt.contact_speed, opt.contact_margin, opt.window_seconds});
  std::vector<char> contact(static_cast<size_t>(T), 0);
  for (int64_t t = 0; t < T;) {
    int64_t e = t;
    while (e < T && slow[e]) ++e;
    if (e - t >= opt.min_contact_frames) std::fill(contact.begin() + t, contact.begin() + e, 1);
    t = e == t ? t + 1 : e;
  }
  // Nobody is airborne for longer than a second (a 1.2 m jump): in a longer stretch without a
  // contact phase (fast spinning footwork, hops in quick succession) the floor is under the
  // lowest point of the surrounding max_flight_seconds, so short hops keep their height.
  const int64_t max_flight = int64_t(std::lround(opt.max_flight_seconds * fps)), half = max_flight / 2;
  std::vector<double> support(static_cast<size_t>(T), 0.0);  // anchored frames' target
  std::vector<char> anchored(contact);
  for (int64_t t = 0; t < T; ++t)
    if (contact[t]) support[t] = -height[t];
  const auto lowest = body::window_min(height, half);
  for (int64_t t = 0; t < T;) {
    int64_t e = t;
    while (e < T && !contact[e]) ++e;
    if (e - t > max_flight)
      for (int64_t s = t; s < e; ++s) support[s] = -lowest[size_t(s)], anchored[s] = 1;
    t = e == t ? t + 1 : e;
  }
  std::vector<double> target(static_cast<size_t>(T));
  int64_t prev = -1;
  for (int64_t t = 0; t < T; ++t) {
    if (!anchored[t]) continue;
    target[t] = support[t];
    // Fill the gap since the previous contact frame (or the start) from its two ends.
    for (int64_t s = prev + 1; s < t; ++s)
      target[s] =
          prev < 0 ? target[t] : target[prev] + (target[t] - target[prev]) * double(s - prev) / double(t - prev);
    prev = t;
  }
  if (prev < 0) {
    std::fill(target.begin(), target.end(), -*std::min_element(height.begin(), height.end()));
  } else {
    for (int64_t s = prev + 1; s < T; ++s) target[s] = target[prev];
  }
  const int64_t R = int64_t(std::ceil(3 * opt.smooth_sigma));
  std::vector<double> gauss(size_t(2 * R + 1), 1.0);  // by offset s - t + R
  if (opt.smooth_sigma > 0)
    for (int64_t d = -R; d <= R; ++d)
      gauss[size_t(d + R)] = std::exp(-0.5 * double(d * d) / (opt.smooth_sigma * opt.smooth_sigma));
  auto smoothed = [&] {
    std::vector<double> out(static_cast<size_t>(T));
    for (int64_t t = 0; t < T; ++t) {
      double sum = 0, wsum = 0;
      for (int64_t s = std::max<int64_t>(0, t - R); s <= std::min<int64_t>(T - 1, t + R); ++s) {
        const double w = gauss[size_t(s - t + R)];
        sum += w * target[s], wsum += w;
      }
      out[t] = std::max(sum / wsum, -height[t]);
    }
    return out;
  };
  auto out = smoothed();
  // What still hovers more than float_height for longer than a flight is floating, not flying:
  // there the lowest joint is put on the floor, and the offsets are smoothed again so that the
  // ends of such a stretch do not pop.
  bool floating = false;
  for (int64_t t = 0; t < T;) {
    int64_t e = t;
    while (e < T && height[e] + out[e] > opt.float_height) ++e;
    if (e - t > max_flight) {
      for (int64_t s = t; s < e; ++s) target[s] = -height[s];
      floating = true;
    }
    t = e == t ? t + 1 : e;
  }
  return floating ? smoothed() : out;
}

std::vector<double> bounded_floor_offsets(std::span<const Vec3> joints, int64_t first, int64_t from, int64_t to,
                                          double fps, const GroundingOptions& opt) {
  if (joints.size() % kNumJoints) throw Error("grounding: joints must be frames x 22");
  if (opt.chunk_frames < 1 || opt.lookback_frames < 0 || opt.lookahead_frames < 0)
    throw Error("grounding: the view must have a positive chunk and no negative sizes");
  const int64_t end = first + int64_t(joints.size() / kNumJoints), C = opt.chunk_frames;
  if (from < first || to > end || from > to) throw Error("grounding: frames out of range");
  std::vector<double> out;
  out.reserve(size_t(to - from));
  for (int64_t c = from / C; c * C < to; ++c) {
    const int64_t a = std::max<int64_t>(0, c * C - opt.lookback_frames),
                  b = std::min<int64_t>(end, (c + 1) * C + opt.lookahead_frames);
    if (a < first) throw Error("grounding: a view reaches before the frames given");
    const auto view =
        floor_offsets(joints.subspan(size_t((a - first) * kNumJoints), size_t((b - a) * kNumJoints)), fps, opt);
    for (int64_t t = std::max(from, c * C); t < std::min(to, (c + 1) * C); ++t) out.push_back(view[size_t(t - a)]);
  }
  return out;
}

int64_t final_frames(int64_t frames, const GroundingOptions& opt) {
  const int64_t ready = frames - opt.lookahead_frames;
  return ready <= 0 ? 0 : ready / opt.chunk_frames * opt.chunk_frames;
}

void ground_motion(body::Motion& m, double fps, const GroundingOptions& opt) {
  const auto joints = body::forward_kinematics(m.rots, m.trans);
  const auto off = bounded_floor_offsets(joints, 0, 0, m.frames(), fps, opt);
  for (int64_t t = 0; t < m.frames(); ++t) m.trans[t].z += off[t];
}

}  // namespace teach::generate
