#include "teach/prepare/label.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "teach/body/facing.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"

namespace teach::prepare {

std::string_view to_string(Primitive p) {
  switch (p) {
    case Primitive::stand:
      return "stand";
    case Primitive::walk:
      return "walk";
    case Primitive::walk_backwards:
      return "walk backwards";
    case Primitive::sidestep:
      return "sidestep";
    case Primitive::run:
      return "run";
    case Primitive::turn:
      return "turn";
    case Primitive::turn_around:
      return "turn around";
    case Primitive::jump:
      return "jump";
    case Primitive::squat:
      return "squat";
    case Primitive::raise_arms:
      return "raise arms";
    case Primitive::wave:
      return "wave";
    case Primitive::kick:
      return "kick";
    case Primitive::transition:
      return "transition";
    case Primitive::other:
      return "other";
  }
  return "?";
}

std::string_view to_string(LabelSource s) {
  switch (s) {
    case LabelSource::segmenter:
      return "segmenter";
    case LabelSource::clip_text:
      return "clip text";
    case LabelSource::human:
      return "human";
  }
  return "?";
}

namespace {

using body::kNumJoints;

// Centred moving average over +-h frames, the window clipped at the ends.
std::vector<double> box_filter(const std::vector<double>& x, int64_t h) {
  const int64_t n = int64_t(x.size());
  std::vector<double> prefix(size_t(n + 1), 0.0), out(size_t(n), 0.0);
  for (int64_t i = 0; i < n; ++i) prefix[size_t(i + 1)] = prefix[size_t(i)] + x[size_t(i)];
  for (int64_t i = 0; i < n; ++i) {
    const int64_t a = std::max<int64_t>(0, i - h), b = std::min<int64_t>(n - 1, i + h);
    out[size_t(i)] = (prefix[size_t(b + 1)] - prefix[size_t(a)]) / double(b - a + 1);
  }
  return out;
}

// Central differences over +-d frames (one-sided at the ends), per second.
std::vector<double> derivative(const std::vector<double>& x, int64_t d, double fps) {
  const int64_t n = int64_t(x.size());
  std::vector<double> out(size_t(n), 0.0);
  for (int64_t i = 0; i < n; ++i) {
    const int64_t a = std::max<int64_t>(0, i - d), b = std::min<int64_t>(n - 1, i + d);
    if (b > a) out[size_t(i)] = (x[size_t(b)] - x[size_t(a)]) * fps / double(b - a);
  }
  return out;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

constexpr double kRadToDeg = 180.0 / kPi;

struct Run {
  int64_t begin, end;
};

// Maximal runs of frames where `in(t)` holds.
template <class Pred>
std::vector<Run> runs_where(int64_t T, Pred in) {
  std::vector<Run> out;
  for (int64_t t = 0; t < T;) {
    if (!in(t)) {
      ++t;
      continue;
    }
    int64_t e = t;
    while (e < T && in(e)) ++e;
    out.push_back({t, e});
    t = e;
  }
  return out;
}

struct FrameLabel {
  Primitive p = Primitive::stand;
  std::string text;
  bool operator==(const FrameLabel&) const = default;
};

bool is_locomotion(Primitive p) {
  return p == Primitive::stand || p == Primitive::walk || p == Primitive::walk_backwards || p == Primitive::sidestep ||
         p == Primitive::run;
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

MotionSignals motion_signals(std::span<const Vec3> joints, double fps, const LabelThresholds& th) {
  if (joints.size() % kNumJoints != 0) throw Error("label: joints are not frames x 22");
  if (!(fps > 0)) throw Error("label: fps must be positive");
  const int64_t T = int64_t(joints.size() / kNumJoints);
  if (T < 2) throw Error("label: a motion needs at least 2 frames");
  auto J = [&](int64_t t) { return &joints[size_t(t * kNumJoints)]; };
  const int64_t h = std::max<int64_t>(1, std::llround(th.smooth_seconds * fps / 2));
  const int64_t d = std::max<int64_t>(1, std::llround(0.1 * fps));

  MotionSignals s;
  const size_t n = size_t(T);
  std::vector<double> px(n), py(n), heading(n), low_l(n), low_r(n);
  double unwrap = 0, prev = 0;
  for (int64_t t = 0; t < T; ++t) {
    const Vec3* j = J(t);
    px[size_t(t)] = j[body::kPelvis].x, py[size_t(t)] = j[body::kPelvis].y;
    const Vec3 f = body::facing_direction(j);
    const double a = std::atan2(f.y, f.x) * kRadToDeg;
    if (t > 0) {
      double step = a - prev;
      while (step > 180) step -= 360;
      while (step < -180) step += 360;
      unwrap += step;
    } else {
      unwrap = a;
    }
    prev = a;
    heading[size_t(t)] = unwrap;
    low_l[size_t(t)] = std::min(j[body::kLeftAnkle].z, j[body::kLeftFoot].z);
    low_r[size_t(t)] = std::min(j[body::kRightAnkle].z, j[body::kRightFoot].z);
  }
  const auto sx = box_filter(px, h), sy = box_filter(py, h);
  const auto vx = derivative(sx, d, fps), vy = derivative(sy, d, fps);
  s.heading_deg = box_filter(heading, h);
  s.turn_rate = derivative(s.heading_deg, d, fps);

  std::vector<double> lowest(n);
  for (int64_t t = 0; t < T; ++t) lowest[size_t(t)] = std::min(low_l[size_t(t)], low_r[size_t(t)]);
  s.floor = quantile(lowest, 0.02);
  // The lower foot's height in frames where it is slow: where a standing foot rests.
  const auto low_speed = derivative(lowest, d, fps);
  std::vector<double> resting;
  for (int64_t t = 0; t < T; ++t)
    if (std::abs(low_speed[size_t(t)]) < 0.2) resting.push_back(lowest[size_t(t)] - s.floor);
  s.contact_height = resting.empty() ? 0.0 : quantile(resting, 0.5);
  std::vector<double> grounded_pelvis;
  s.speed.resize(size_t(T)), s.travel_deg.resize(size_t(T)), s.pelvis_drop.resize(size_t(T));
  s.foot_height.resize(size_t(T)), s.left_foot.resize(size_t(T)), s.right_foot.resize(size_t(T));
  s.left_wrist_over_head.resize(size_t(T)), s.right_wrist_over_head.resize(size_t(T));
  for (int64_t t = 0; t < T; ++t) {
    const Vec3* j = J(t);
    const size_t i = size_t(t);
    s.speed[i] = std::hypot(vx[i], vy[i]);
    const Vec3 f = body::facing_direction(j);
    const double fn = std::hypot(f.x, f.y);
    if (fn > 1e-9 && s.speed[i] > 1e-9) {
      const double fx = f.x / fn, fy = f.y / fn;
      // Left of the facing is (-fy, fx).
      s.travel_deg[i] = std::atan2(-fy * vx[i] + fx * vy[i], fx * vx[i] + fy * vy[i]) * kRadToDeg;
    }
    s.left_foot[i] = low_l[i] - s.floor, s.right_foot[i] = low_r[i] - s.floor;
    s.foot_height[i] = lowest[i] - s.floor - s.contact_height;
    s.left_wrist_over_head[i] = j[body::kLeftWrist].z - j[body::kHead].z;
    s.right_wrist_over_head[i] = j[body::kRightWrist].z - j[body::kHead].z;
    if (s.foot_height[i] < 0.03) grounded_pelvis.push_back(j[body::kPelvis].z - s.floor);
  }
  // Standing height: the upper quartile of the pelvis while a foot is down (a squat or a bow is
  // the minority of a clip's grounded frames; a clip that crouches throughout reads as standing).
  s.stand_pelvis = grounded_pelvis.empty() ? 0.0 : quantile(grounded_pelvis, 0.75);
  for (int64_t t = 0; t < T; ++t) s.pelvis_drop[size_t(t)] = s.stand_pelvis - (J(t)[body::kPelvis].z - s.floor);
  return s;
}

std::vector<LabelSegment> segment_motion(std::span<const Vec3> joints, double fps, const LabelThresholds& th) {
  const auto s = motion_signals(joints, fps, th);
  const int64_t T = int64_t(s.speed.size());
  auto J = [&](int64_t t) { return &joints[size_t(t * kNumJoints)]; };
  auto frames_of = [&](double seconds) { return std::max<int64_t>(1, std::llround(seconds * fps)); };
  std::vector<FrameLabel> lab(static_cast<size_t>(T));

  // 1. Locomotion by speed and by the direction of travel against the facing.
  for (int64_t t = 0; t < T; ++t) {
    const size_t i = size_t(t);
    const double v = s.speed[i], a = s.travel_deg[i];
    if (v < th.stand_speed)
      lab[i] = {Primitive::stand, "stand"};
    else if (v >= th.run_speed)
      lab[i] = {Primitive::run, "run"};
    else if (std::abs(a) >= th.backwards_deg)
      lab[i] = {Primitive::walk_backwards, "walk backwards"};
    else if (std::abs(a) >= th.sideways_deg)
      lab[i] = {Primitive::sidestep, a > 0 ? "sidestep left" : "sidestep right"};
    else
      lab[i] = {Primitive::walk, "walk"};
  }

  // 2. Turns: stretches turning at least turn_rate_deg one way, widened while still turning at a
  // third of that rate, that turn at least turn_min_deg in all.
  for (const int sign : {1, -1}) {
    const auto cores = runs_where(T, [&](int64_t t) { return sign * s.turn_rate[size_t(t)] >= th.turn_rate_deg; });
    int64_t last_end = 0;
    for (auto r : cores) {
      if (r.begin < last_end) continue;  // inside the previous widened turn
      while (r.begin > 0 && sign * s.turn_rate[size_t(r.begin - 1)] >= th.turn_rate_deg / 3) --r.begin;
      while (r.end < T && sign * s.turn_rate[size_t(r.end)] >= th.turn_rate_deg / 3) ++r.end;
      last_end = r.end;
      // The facing held before against after (turn_hold_seconds each side), so that a twist of
      // the torso that comes back is no turn.
      const int64_t hold = std::max<int64_t>(1, std::llround(th.turn_hold_seconds * fps));
      auto mean_heading = [&](int64_t a, int64_t b) {
        a = std::clamp<int64_t>(a, 0, T - 1), b = std::clamp<int64_t>(b, a + 1, T);
        double m = 0;
        for (int64_t t = a; t < b; ++t) m += s.heading_deg[size_t(t)];
        return m / double(b - a);
      };
      const double total = mean_heading(r.end, r.end + hold) - mean_heading(r.begin - hold, r.begin);
      if (std::abs(total) < th.turn_min_deg || sign * total < 0) continue;
      double mean_speed = 0;
      for (int64_t t = r.begin; t < r.end; ++t) mean_speed += s.speed[size_t(t)];
      mean_speed /= double(r.end - r.begin);
      const bool around = std::abs(total) >= th.turn_around_deg;
      const std::string how = mean_speed < th.turn_in_place_speed ? " in place"
                              : mean_speed >= th.run_speed        ? " while running"
                                                                  : " while walking";
      const FrameLabel fl =
          around ? FrameLabel{Primitive::turn_around, "turn around" + how}
                 : FrameLabel{Primitive::turn, std::string(total > 0 ? "turn left" : "turn right") + how};
      for (int64_t t = r.begin; t < r.end; ++t) lab[size_t(t)] = fl;
    }
  }

  // 3. Arms: a wrist over the head raises that arm; a wrist over its shoulder that swings
  // sideways back and forth waves.
  for (int64_t t = 0; t < T; ++t) {
    const bool l = s.left_wrist_over_head[size_t(t)] > th.arm_over_head_m;
    const bool r = s.right_wrist_over_head[size_t(t)] > th.arm_over_head_m;
    if (l && r)
      lab[size_t(t)] = {Primitive::raise_arms, "raise both arms"};
    else if (l || r)
      lab[size_t(t)] = {Primitive::raise_arms, l ? "raise the left arm" : "raise the right arm"};
  }
  const int64_t d = std::max<int64_t>(1, std::llround(0.1 * fps));
  // Named members rather than structured bindings: clang 14 (clang-tidy) cannot capture those.
  struct Arm {
    int wrist, shoulder;
    const char* name;
  };
  for (const Arm& arm : {Arm{body::kLeftWrist, body::kLeftShoulder, "wave the left hand"},
                         Arm{body::kRightWrist, body::kRightShoulder, "wave the right hand"}}) {
    const int wrist = arm.wrist, shoulder = arm.shoulder;
    const char* name = arm.name;
    // The wrist's sideways position in the body frame.
    std::vector<double> side{};
    side.resize(size_t(T));
    for (int64_t t = 0; t < T; ++t) {
      const Vec3* j = J(t);
      const Vec3 f = body::facing_direction(j);
      const double fn = std::max(1e-9, std::hypot(f.x, f.y));
      const Vec3 rel = j[wrist] - j[body::kSpine3];
      side[size_t(t)] = (-f.y * rel.x + f.x * rel.y) / fn;
    }
    const auto vside = derivative(side, d, fps);
    const auto raised =
        runs_where(T, [&](int64_t t) { return J(t)[wrist].z - J(t)[shoulder].z > th.wave_over_shoulder_m; });
    for (const auto& r : raised) {
      int swings = 0, last = 0;
      for (int64_t t = r.begin; t < r.end; ++t) {
        const double v = vside[size_t(t)];
        const int sgn = v >= th.wave_min_speed ? 1 : v <= -th.wave_min_speed ? -1 : 0;
        if (sgn != 0 && sgn != last) {
          if (last != 0) ++swings;
          last = sgn;
        }
      }
      if (swings < th.wave_min_swings) continue;
      for (int64_t t = r.begin; t < r.end; ++t) lab[size_t(t)] = {Primitive::wave, name};
    }
  }

  const int64_t margin = frames_of(th.event_margin_seconds);
  auto mark = [&](Run r, const FrameLabel& fl) {
    r.begin = std::max<int64_t>(0, r.begin - margin), r.end = std::min(T, r.end + margin);
    for (int64_t t = r.begin; t < r.end; ++t) lab[size_t(t)] = fl;
  };
  // 4. Squats: the pelvis well under its standing height with a foot on the floor (lower than
  // squat_drop_m + 0.4 m under it is lying or crawling, not a squat).
  for (auto r : runs_where(T, [&](int64_t t) {
         const double drop = s.pelvis_drop[size_t(t)];
         return drop >= th.squat_drop_m && drop < th.squat_drop_m + 0.4 && s.foot_height[size_t(t)] < 0.1;
       })) {
    if (r.end - r.begin < frames_of(th.min_event_seconds)) continue;
    while (r.begin > 0 && s.pelvis_drop[size_t(r.begin - 1)] >= th.squat_edge_m) --r.begin;
    while (r.end < T && s.pelvis_drop[size_t(r.end)] >= th.squat_edge_m) ++r.end;
    for (int64_t t = r.begin; t < r.end; ++t) lab[size_t(t)] = {Primitive::squat, "squat"};
  }
  // 5. Kicks: one foot high, its leg stretched (the ankle near the knee's height or above: a knee
  // raise keeps the shin down), while the other foot stays down.
  struct Leg {
    const std::vector<double>*foot, *other;
    int ankle, knee;
  };
  for (const Leg& leg : {Leg{&s.left_foot, &s.right_foot, body::kLeftAnkle, body::kLeftKnee},
                         Leg{&s.right_foot, &s.left_foot, body::kRightAnkle, body::kRightKnee}})
    for (const auto& r : runs_where(T, [&](int64_t t) {
           return (*leg.foot)[size_t(t)] >= th.kick_height_m &&
                  (*leg.other)[size_t(t)] < s.contact_height + th.airborne_m &&
                  J(t)[leg.ankle].z >= J(t)[leg.knee].z - th.kick_shin_drop_m;
         }))
      mark(r, {Primitive::kick, "kick"});
  // 6. Jumps: both feet in the air long enough, the pelvis rising over its standing height.
  for (const auto& r : runs_where(T, [&](int64_t t) { return s.foot_height[size_t(t)] > th.airborne_m; })) {
    if (r.end - r.begin < frames_of(th.jump_min_seconds)) continue;
    double rise = -1e9;
    for (int64_t t = r.begin; t < r.end; ++t) rise = std::max(rise, -s.pelvis_drop[size_t(t)]);
    if (rise < th.jump_rise_m) continue;
    const Vec3 a = J(r.begin)[body::kPelvis], b = J(r.end - 1)[body::kPelvis];
    const bool forward = std::hypot(b.x - a.x, b.y - a.y) >= th.jump_forward_m;
    mark(r, {Primitive::jump, forward ? "jump forward" : "jump"});
  }

  // Runs of equal labels; too short ones become transition; equal labels across a short
  // transition join; slivers of transition join the segment before.
  std::vector<LabelSegment> segs;
  for (int64_t t = 0; t < T;) {
    int64_t e = t;
    while (e < T && lab[size_t(e)] == lab[size_t(t)]) ++e;
    segs.push_back({t, e, lab[size_t(t)].p, lab[size_t(t)].text});
    t = e;
  }
  auto merge_equal = [](std::vector<LabelSegment>& v) {
    std::vector<LabelSegment> out;
    for (auto& g : v) {
      if (!out.empty() && out.back().label == g.label)
        out.back().end = g.end;
      else
        out.push_back(std::move(g));
    }
    v = std::move(out);
  };
  for (auto& g : segs) {
    const int64_t need = frames_of(is_locomotion(g.primitive) ? th.min_action_seconds : th.min_event_seconds);
    if (g.end - g.begin < need) g.primitive = Primitive::transition, g.label = "transition";
  }
  merge_equal(segs);
  const int64_t gap = frames_of(th.gap_fill_seconds), sliver = frames_of(0.1);
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < segs.size(); ++i) {
      if (segs[i].primitive != Primitive::transition) continue;
      const int64_t n = segs[i].end - segs[i].begin;
      const bool between_equal = i > 0 && i + 1 < segs.size() && segs[i - 1].label == segs[i + 1].label;
      if (between_equal && n <= gap) {
        segs[i].primitive = segs[i - 1].primitive, segs[i].label = segs[i - 1].label, changed = true;
      } else if (n < sliver && segs.size() > 1) {
        const size_t j = i > 0 ? i - 1 : i + 1;
        segs[i].primitive = segs[j].primitive, segs[i].label = segs[j].label, changed = true;
      }
    }
    merge_equal(segs);
  }
  return segs;
}

namespace {

// The words of a clip text that name primitive actions (or only qualify them), and context
// words that say nothing about the motion; a text made of these alone is a list of actions.
const std::set<std::string>& action_words() {
  static const std::set<std::string> words = {
      "walk",       "walking",  "walks",      "slow",      "fast",     "run",    "running", "runs",
      "jog",        "jogging",  "stride",     "stop",      "stops",    "sudden", "start",   "starts",
      "turn",       "turns",    "turning",    "veer",      "left",     "right",  "around",  "90-degree",
      "180-degree", "stand",    "standing",   "idle",      "still",    "jump",   "jumps",   "jumping",
      "forward",    "forwards", "backward",   "backwards", "sideways", "up",     "down",    "hop",
      "hops",       "leap",     "high",       "and",       "on",       "one",    "foot",    "in",
      "place",      "navigate", "playground", "then",      "kick",     "kicks",  "squat",   "squats"};
  return words;
}

std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> out;
  std::string w;
  for (const char c : lower(text)) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || (c & 0x80)) {
      w += c;
    } else if (!w.empty()) {
      out.push_back(w);
      w.clear();
    }
  }
  if (!w.empty()) out.push_back(w);
  // A lone dash (" - ") separates, it is not a word.
  std::erase(out, "-");
  return out;
}

}  // namespace

ClipTextKind classify_clip_text(const std::string& text) {
  const auto words = words_of(text);
  if (words.empty()) return ClipTextKind::specific;
  for (const auto& w : words)
    if (!action_words().count(w)) return ClipTextKind::specific;
  return ClipTextKind::actions;
}

std::vector<MergedSegment> merge_with_clip_text(const std::vector<LabelSegment>& segments, int64_t frames,
                                                const std::string& clip_text, double fps) {
  std::vector<MergedSegment> out;
  if (segments.empty() || segments.front().begin != 0 || segments.back().end != frames)
    throw Error("label: the segments do not tile the clip's " + std::to_string(frames) + " frames");
  if (classify_clip_text(clip_text) == ClipTextKind::actions) {
    for (const auto& g : segments) out.push_back({g.begin, g.end, g.label, LabelSource::segmenter});
    return out;
  }
  // A specific text: standing of a second or more where the clip begins or ends stays
  // standing (with the transition next to it); the rest is the clip's own text.
  const int64_t second = std::llround(fps);
  size_t head = 0, tail = segments.size();
  if (segments.front().primitive == Primitive::stand && segments.front().end - segments.front().begin >= second) {
    head = 1;
    if (head < segments.size() && segments[head].primitive == Primitive::transition) ++head;
  }
  const auto& last = segments.back();
  if (tail > head && last.primitive == Primitive::stand && last.end - last.begin >= second) {
    tail = segments.size() - 1;
    if (tail > head && segments[tail - 1].primitive == Primitive::transition) --tail;
  }
  if (head >= tail) {  // the clip stands throughout its text's action: keep the segmenter's view
    for (const auto& g : segments) out.push_back({g.begin, g.end, g.label, LabelSource::segmenter});
    return out;
  }
  for (size_t i = 0; i < head; ++i)
    out.push_back({segments[i].begin, segments[i].end, segments[i].label, LabelSource::segmenter});
  out.push_back({segments[head].begin, segments[tail - 1].end, clip_text, LabelSource::clip_text});
  for (size_t i = tail; i < segments.size(); ++i)
    out.push_back({segments[i].begin, segments[i].end, segments[i].label, LabelSource::segmenter});
  return out;
}

Primitive primitive_of(const std::string& label) {
  // The segmenter's own labels, and the spellings human labels use for the same actions.
  static const std::map<std::string, Primitive> exact = {
      {"stand", Primitive::stand},
      {"standing", Primitive::stand},
      {"stand still", Primitive::stand},
      {"stand idle", Primitive::stand},
      {"walk", Primitive::walk},
      {"walk forward", Primitive::walk},
      {"walking", Primitive::walk},
      {"walk backwards", Primitive::walk_backwards},
      {"walk backward", Primitive::walk_backwards},
      {"sidestep left", Primitive::sidestep},
      {"sidestep right", Primitive::sidestep},
      {"side step", Primitive::sidestep},
      {"run", Primitive::run},
      {"jog", Primitive::run},
      {"running", Primitive::run},
      {"jogging", Primitive::run},
      {"jump", Primitive::jump},
      {"jump forward", Primitive::jump},
      {"hop", Primitive::jump},
      {"squat", Primitive::squat},
      {"squats", Primitive::squat},
      {"crouch", Primitive::squat},
      {"raise both arms", Primitive::raise_arms},
      {"raise the left arm", Primitive::raise_arms},
      {"raise the right arm", Primitive::raise_arms},
      {"raise arms", Primitive::raise_arms},
      {"wave the left hand", Primitive::wave},
      {"wave the right hand", Primitive::wave},
      {"wave", Primitive::wave},
      {"kick", Primitive::kick},
      {"transition", Primitive::transition},
      {"turn", Primitive::turn},
      {"semi turn right", Primitive::turn},
      {"semi turn left", Primitive::turn},
      {"turn left", Primitive::turn},
      {"turn right", Primitive::turn},
      {"turn around", Primitive::turn_around},
  };
  const std::string l = lower(label);
  if (const auto it = exact.find(l); it != exact.end()) return it->second;
  // "turn left while walking", "turn around in place", ...
  if (l.starts_with("turn around ")) return Primitive::turn_around;
  if (l.starts_with("turn left ") || l.starts_with("turn right ")) return Primitive::turn;
  return Primitive::other;
}

}  // namespace teach::prepare
