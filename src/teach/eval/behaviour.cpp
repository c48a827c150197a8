#include "teach/eval/behaviour.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "teach/body/facing.h"
#include "teach/body/fk.h"
#include "teach/core/error.h"
#include "teach/data/dataset_motion.h"
#include "teach/eval/faithfulness.h"
#include "teach/eval/metrics.h"
#include "teach/text/paraphrases.h"

namespace teach::eval {
namespace {

constexpr int kJ = body::kNumJoints;

struct View {
  const std::vector<double>& j;
  int64_t frames() const { return int64_t(j.size() / (kJ * 3)); }
  Vec3 at(int64_t t, int joint) const {
    const double* p = &j[size_t((t * kJ + joint) * 3)];
    return {p[0], p[1], p[2]};
  }
  std::vector<Vec3> frame(int64_t t) const {
    std::vector<Vec3> f(kJ);
    for (int k = 0; k < kJ; ++k) f[size_t(k)] = at(t, k);
    return f;
  }
};

double ground_distance(const Vec3& a, const Vec3& b) { return std::hypot(a.x - b.x, a.y - b.y); }

// The root's farthest point from where it starts, in the ground plane.
double travel(const View& v, int64_t b, int64_t e) {
  double m = 0;
  const Vec3 p0 = v.at(b, body::kPelvis);
  for (int64_t t = b; t < e; ++t) m = std::max(m, ground_distance(v.at(t, body::kPelvis), p0));
  return m;
}

// Mean speed along the root's path sampled every 5 frames (a stride's sway does not count).
double mean_speed(const View& v, int64_t b, int64_t e) {
  if (e - b < 2) return 0;
  double path = 0;
  int64_t t = b;
  for (; t + 5 < e; t += 5) path += ground_distance(v.at(t + 5, body::kPelvis), v.at(t, body::kPelvis));
  path += ground_distance(v.at(e - 1, body::kPelvis), v.at(t, body::kPelvis));
  return path * 30.0 / double(e - 1 - b);
}

// Facing change from the first 10 frames to the last 10, unwrapped (degrees, left positive).
double facing_change(const View& v, int64_t b, int64_t e) {
  std::vector<double> h;
  double unwrap = 0, prev = 0;
  for (int64_t t = b; t < e; ++t) {
    const double a = body::facing_degrees(v.frame(t).data());
    if (t > b) {
      double step = a - prev;
      while (step > 180) step -= 360;
      while (step < -180) step += 360;
      unwrap += step;
    } else {
      unwrap = a;
    }
    prev = a;
    h.push_back(unwrap);
  }
  const size_t n = std::min<size_t>(10, std::max<size_t>(1, h.size() / 3));
  double first = 0, last = 0;
  for (size_t i = 0; i < n; ++i) first += h[i], last += h[h.size() - 1 - i];
  return (last - first) / double(n);
}

double lowest_foot(const View& v, int64_t t, int side) {
  const int ankle = side ? body::kRightAnkle : body::kLeftAnkle, foot = side ? body::kRightFoot : body::kLeftFoot;
  return std::min(v.at(t, ankle).z, v.at(t, foot).z);
}

int64_t sideways_swings(const View& v, int64_t b, int64_t e, int wrist, int shoulder) {
  std::vector<double> side;
  std::vector<char> raised;
  for (int64_t t = b; t < e; ++t) {
    const auto f = v.frame(t);
    const Vec3 d = body::facing_direction(f.data());
    const double n = std::max(1e-9, std::hypot(d.x, d.y));
    const Vec3 rel = f[size_t(wrist)] - f[body::kSpine3];
    side.push_back((-d.y * rel.x + d.x * rel.y) / n);
    raised.push_back(f[size_t(wrist)].z - f[size_t(shoulder)].z > 0.1);
  }
  int64_t swings = 0;
  int last = 0;
  for (size_t i = 1; i + 1 < side.size(); ++i) {
    if (!raised[i]) continue;
    const double vel = (side[i + 1] - side[i - 1]) * 15.0;  // m/s at 30 fps
    const int sgn = vel >= 0.3 ? 1 : vel <= -0.3 ? -1 : 0;
    if (sgn != 0 && sgn != last) {
      if (last != 0) ++swings;
      last = sgn;
    }
  }
  return swings;
}

}  // namespace

const std::vector<BehaviourCase>& behaviour_suite() {
  auto a = [](const char* text, double seconds) { return teach::Action{text, int64_t(std::lround(seconds * 30))}; };
  static const std::vector<BehaviourCase> suite = {
      {"stand still", {a("stand still", 3)}, Check::stands_still, {{"stand"}}, "stand"},
      {"walk", {a("walk", 3)}, Check::walks, {{"walk"}}, "walk"},
      {"run", {a("run", 2)}, Check::runs, {{"run"}}, "run"},
      {"walk backwards", {a("walk backwards", 3)}, Check::walks_backwards, {{"walk backwards"}}, "walk backwards"},
      {"turn around",
       {a("turn around", 3)},
       Check::turns_around,
       {{"turn around in place", "turn around while walking"}},
       "turn around in place"},
      {"turn left",
       {a("turn left", 3)},
       Check::turns_left,
       {{"turn left while walking", "turn left in place"}},
       "turn left while walking"},
      {"turn right",
       {a("turn right", 3)},
       Check::turns_right,
       {{"turn right while walking", "turn right in place"}},
       "turn right while walking"},
      {"jump", {a("jump", 2)}, Check::jumps, {{"jump", "jump forward"}}, "jump"},
      {"kick", {a("kick", 2)}, Check::kicks, {{"kick"}}, "kick"},
      {"squat", {a("squat", 3)}, Check::squats, {{"squat"}}, "squat"},
      {"raise both arms", {a("raise both arms", 2)}, Check::raises_both_arms, {{"raise both arms"}}, "raise both arms"},
      {"raise the right arm",
       {a("raise the right arm", 2)},
       Check::raises_right_arm,
       {{"raise the right arm"}},
       "raise the right arm"},
      {"wave the right hand",
       {a("wave the right hand", 3)},
       Check::waves_right,
       {{"wave the right hand"}},
       "wave the right hand"},
      {"walk, then stand still",
       {a("walk", 3), a("stand still", 3)},
       Check::slows_down,
       {{"walk"}, {"stand"}},
       "stand",
       1},
      {"walk, turn around, walk",
       {a("walk", 3), a("turn around", 2), a("walk", 3)},
       Check::comes_back,
       {{"walk"}, {"turn around in place", "turn around while walking"}, {"walk"}},
       "turn around in place",
       1},
      {"stand still, then jump",
       {a("stand still", 2), a("jump", 2)},
       Check::stands_then_jumps,
       {{"stand"}, {"jump", "jump forward"}},
       "jump",
       1},
  };
  return suite;
}

CheckValue run_check(Check c, const std::vector<double>& joints, const std::vector<int64_t>& lengths) {
  const View v{joints};
  const int64_t T = v.frames();
  if (T < 2 || joints.size() != size_t(T * kJ * 3)) throw Error("behaviour: a motion of at least 2 frames x 22 x 3");
  std::vector<int64_t> start = {0};
  for (const int64_t n : lengths) start.push_back(start.back() + n);
  if (start.back() != T) throw Error("behaviour: the action lengths do not sum to the motion's frames");
  auto need = [&](size_t n) {
    if (lengths.size() != n) throw Error("behaviour: this check needs " + std::to_string(n) + " actions");
  };
  switch (c) {
    case Check::stands_still: {
      const double d = travel(v, 0, T);
      return {d < 0.2, d};
    }
    case Check::walks: {
      const double d = travel(v, 0, T);
      return {d >= 1.5, d};
    }
    case Check::runs: {
      const double s = mean_speed(v, 0, T);
      return {s >= 2.0, s};
    }
    case Check::walks_backwards: {
      const auto f0 = v.frame(0);
      const Vec3 face = body::facing_direction(f0.data());
      const double n = std::max(1e-9, std::hypot(face.x, face.y));
      const Vec3 d = v.at(T - 1, body::kPelvis) - v.at(0, body::kPelvis);
      const double back = -(d.x * face.x + d.y * face.y) / n;
      return {back >= 0.75, back};
    }
    case Check::turns_around: {
      const double a = facing_change(v, 0, T);
      return {std::abs(a) >= 135, a};
    }
    case Check::turns_left: {
      const double a = facing_change(v, 0, T);
      return {a >= 60, a};
    }
    case Check::turns_right: {
      const double a = facing_change(v, 0, T);
      return {a <= -60, a};
    }
    case Check::jumps: {
      double m = -1e9;
      for (int64_t t = 0; t < T; ++t) m = std::max(m, v.at(t, body::kPelvis).z);
      const double rise = m - v.at(0, body::kPelvis).z;
      return {rise >= 0.15, rise};
    }
    case Check::kicks: {
      double floor = 1e9, top = -1e9;
      for (int64_t t = 0; t < T; ++t)
        for (int side = 0; side < 2; ++side) {
          floor = std::min(floor, lowest_foot(v, t, side));
          top = std::max(top, lowest_foot(v, t, side));
        }
      return {top - floor >= 0.4, top - floor};
    }
    case Check::squats: {
      double m = 1e9;
      for (int64_t t = 0; t < T; ++t) m = std::min(m, v.at(t, body::kPelvis).z);
      const double drop = v.at(0, body::kPelvis).z - m;
      return {drop >= 0.25, drop};
    }
    case Check::raises_both_arms:
    case Check::raises_right_arm: {
      int64_t n = 0;
      for (int64_t t = 0; t < T; ++t) {
        const double head = v.at(t, body::kHead).z;
        const bool r = v.at(t, body::kRightWrist).z > head, l = v.at(t, body::kLeftWrist).z > head;
        n += c == Check::raises_both_arms ? (r && l) : r;
      }
      return {n >= 5, double(n)};
    }
    case Check::waves_right: {
      const int64_t s = sideways_swings(v, 0, T, body::kRightWrist, body::kRightShoulder);
      return {s >= 3, double(s)};
    }
    case Check::slows_down: {
      need(2);
      const double first = mean_speed(v, 0, start[1]);
      const double second = mean_speed(v, std::max(start[1], T - 60), T);
      const double ratio = first > 1e-6 ? second / first : 1.0;
      return {first > 0.3 && ratio <= 0.4, ratio};
    }
    case Check::comes_back: {
      need(3);
      const Vec3 d1 = v.at(start[1] - 1, body::kPelvis) - v.at(0, body::kPelvis);
      const Vec3 d3 = v.at(T - 1, body::kPelvis) - v.at(start[2], body::kPelvis);
      const double n1 = std::hypot(d1.x, d1.y), n3 = std::hypot(d3.x, d3.y);
      if (n1 < 0.3 || n3 < 0.3) return {false, 1.0};
      const double cosine = (d1.x * d3.x + d1.y * d3.y) / (n1 * n3);
      return {cosine < -0.5, cosine};
    }
    case Check::stands_then_jumps: {
      need(2);
      const double still = travel(v, 0, start[1]);
      double base = 0, top = -1e9;
      for (int64_t t = 0; t < start[1]; ++t) base += v.at(t, body::kPelvis).z;
      base /= double(start[1]);
      for (int64_t t = start[1]; t < T; ++t) top = std::max(top, v.at(t, body::kPelvis).z);
      return {still < 0.2 && top - base >= 0.15, top - base};
    }
  }
  return {};
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::vector<double> joints_of(const data::Dataset& ds, int32_t clip, int64_t b, int64_t e) {
  const auto m = data::clip_motion(ds, clip, b, e);
  const auto J = body::forward_kinematics(m.rots, m.trans);
  std::vector<double> out;
  out.reserve(J.size() * 3);
  for (const auto& p : J) out.insert(out.end(), {p.x, p.y, p.z});
  return out;
}

struct Movement {
  double amplitude = 0, jerk = 0;
};
Movement movement_of(const std::vector<double>& joints) {
  const int64_t T = int64_t(joints.size() / (kJ * 3));
  const auto seq = from_zup(joints.data(), T);
  Movement m;
  m.amplitude = motion_amplitude(pose_features(seq));
  const auto curve = jerk_curve(seq);
  for (const double x : curve) m.jerk += x;
  if (!curve.empty()) m.jerk /= double(curve.size());
  return m;
}

// Mirrored clips carry mirrored labels already ("turn left" of a mirror is its "turn right").
bool label_in(const std::string& label, const std::vector<std::string>& labels) {
  return std::find(labels.begin(), labels.end(), label) != labels.end();
}

// Real instances of a case: per action, its frames [b, e) in one clip.
struct RealInstance {
  int32_t clip;
  std::vector<std::pair<int64_t, int64_t>> actions;
};

std::vector<RealInstance> real_instances(const data::Dataset& ds, const BehaviourCase& c) {
  constexpr size_t kMaxInstances = 200;
  std::vector<RealInstance> out;
  const size_t n = c.actions.size();
  if (n == 1) {
    for (const auto& s : ds.segments) {
      if (out.size() >= kMaxInstances) break;
      if (!label_in(s.text, c.real_labels[0]) || s.end - s.begin < 15) continue;
      out.push_back({s.clip, {{s.begin, std::min(s.end, s.begin + c.actions[0].frames)}}});
    }
    return out;
  }
  if (n == 2) {
    for (const auto& p : ds.pairs) {
      if (out.size() >= kMaxInstances) break;
      if (p.source != data::PairSource::action_change) continue;
      if (!label_in(p.text_a, c.real_labels[0]) || !label_in(p.text_b, c.real_labels[1])) continue;
      out.push_back({p.clip, {{p.a_begin, p.t_begin}, {p.t_begin, p.b_end}}});
    }
    return out;
  }
  // Three actions: consecutive labelled segments of one clip (transitions between them, under
  // half a second, go to the later one).
  for (size_t i = 0; i + 2 < ds.segments.size() && out.size() < kMaxInstances; ++i) {
    const auto &s0 = ds.segments[i], &s1 = ds.segments[i + 1], &s2 = ds.segments[i + 2];
    if (s0.clip != s1.clip || s1.clip != s2.clip) continue;
    if (s1.begin - s0.end > 15 || s2.begin - s1.end > 15) continue;
    if (!label_in(s0.text, c.real_labels[0]) || !label_in(s1.text, c.real_labels[1]) ||
        !label_in(s2.text, c.real_labels[2]))
      continue;
    out.push_back({s0.clip, {{s0.begin, s1.begin}, {s1.begin, s2.begin}, {s2.begin, s2.end}}});
  }
  return out;
}

}  // namespace

double max_torso_tilt_deg(const std::vector<double>& joints_zup) {
  constexpr int kPelvis = 0, kNeck = 12;
  double worst = 0;
  for (size_t t = 0; t + kJ * 3 <= joints_zup.size(); t += kJ * 3) {
    const double* p = &joints_zup[t + kPelvis * 3];
    const double* n = &joints_zup[t + kNeck * 3];
    const double dx = n[0] - p[0], dy = n[1] - p[1], dz = n[2] - p[2];
    const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (len > 0) worst = std::max(worst, std::acos(std::clamp(dz / len, -1.0, 1.0)) * 180 / M_PI);
  }
  return worst;
}

BehaviourReport evaluate_behaviour(const std::string& label, const generate::Generator& gen, const data::Dataset* real,
                                   const BehaviourOptions& opt) {
  BehaviourReport rep;
  rep.label = label;
  text::ParaphraseTable table;
  if (!opt.paraphrases.empty()) table = text::load_paraphrases(opt.paraphrases);
  const auto& suite = behaviour_suite();
  for (size_t ci = 0; ci < suite.size(); ++ci) {
    const auto& c = suite[ci];
    CaseResult r;
    r.name = c.name;
    for (size_t i = 0; i < c.actions.size(); ++i) r.prompt += (i ? " | " : "") + c.actions[i].text;
    std::vector<int64_t> lengths;
    for (const auto& a : c.actions) lengths.push_back(a.frames);
    // Real segments: the ceiling, and the movement the samples are compared with.
    Movement real_move;
    int64_t real_n = 0;
    std::vector<double> real_values;
    if (real) {
      for (const auto& inst : real_instances(*real, c)) {
        const auto j = joints_of(*real, inst.clip, inst.actions.front().first, inst.actions.back().second);
        std::vector<int64_t> len;
        for (const auto& [b, e] : inst.actions) len.push_back(e - b);
        const auto cv = run_check(c.check, j, len);
        r.real_passed += cv.pass;
        ++r.real_count;
        real_values.push_back(cv.value);
        if (c.actions.size() == 1) {
          const auto m = movement_of(j);
          real_move.amplitude += m.amplitude, real_move.jerk += m.jerk, ++real_n;
        }
      }
    }
    r.real_value = median(real_values);
    auto sample = [&](const std::vector<teach::Action>& actions, uint64_t seed, bool mean) {
      generate::GenerateOptions g;
      g.seed = seed, g.mean = mean, g.ground = opt.ground, g.threads = 1;
      const auto m = gen.generate(actions, g);
      return std::pair{run_check(c.check, m.joints, lengths), m.joints};
    };
    std::vector<double> values;
    Movement move;
    for (int64_t s = 0; s < opt.seeds; ++s) {
      const auto [cv, joints] = sample(c.actions, 2'000'000 + 100 * ci + uint64_t(s), false);
      r.passed += cv.pass, ++r.seeds;
      r.tilted += max_torso_tilt_deg(joints) > kMaxTorsoTiltDeg;
      values.push_back(cv.value);
      if (c.actions.size() == 1) {
        const auto m = movement_of(joints);
        move.amplitude += m.amplitude, move.jerk += m.jerk;
      }
    }
    r.value = median(values);
    r.mean_passed = sample(c.actions, 0, true).first.pass;
    if (real_n > 0 && r.seeds > 0 && real_move.amplitude > 0 && real_move.jerk > 0) {
      r.amplitude_ratio = (move.amplitude / double(r.seeds)) / (real_move.amplitude / double(real_n));
      r.jerk_ratio = (move.jerk / double(r.seeds)) / (real_move.jerk / double(real_n));
    }
    if (const auto it = table.heldout.find(c.paraphrase_label); it != table.heldout.end() && !it->second.empty()) {
      auto actions = c.actions;
      actions[c.tested_action].text = it->second.front();
      r.heldout_prompt = it->second.front();
      for (int64_t s = 0; s < opt.seeds; ++s) {
        r.heldout_passed += sample(actions, 3'000'000 + 100 * ci + uint64_t(s), false).first.pass;
        ++r.heldout_seeds;
      }
    }
    rep.cases.push_back(std::move(r));
  }
  return rep;
}

nlohmann::json BehaviourReport::to_json() const {
  nlohmann::json cs = nlohmann::json::array();
  for (const auto& c : cases)
    cs.push_back({{"name", c.name},
                  {"prompt", c.prompt},
                  {"passed", c.passed},
                  {"seeds", c.seeds},
                  {"mean_passed", c.mean_passed},
                  {"heldout_prompt", c.heldout_prompt},
                  {"heldout_passed", c.heldout_passed},
                  {"heldout_seeds", c.heldout_seeds},
                  {"real_passed", c.real_passed},
                  {"real_count", c.real_count},
                  {"value_median", c.value},
                  {"real_value_median", c.real_value},
                  {"amplitude_ratio", c.amplitude_ratio},
                  {"jerk_ratio", c.jerk_ratio},
                  {"tilted", c.tilted}});
  return {{"label", label}, {"cases", cs}};
}

std::string behaviour_markdown(const std::vector<BehaviourReport>& reports) {
  std::ostringstream out;
  char buf[1024];
  if (reports.empty()) return "";
  const auto& suite = behaviour_suite();
  out << "| case | real segments pass |";
  for (const auto& r : reports) out << ' ' << r.label << ": sampled | mean | held-out paraphrase |";
  out << "\n|---|---|";
  for (size_t i = 0; i < reports.size(); ++i) out << "---|---|---|";
  out << '\n';
  for (size_t ci = 0; ci < reports[0].cases.size(); ++ci) {
    const auto& c0 = reports[0].cases[ci];
    if (c0.real_count)
      std::snprintf(buf, sizeof buf, "%lld / %lld (median %.2f)", (long long)c0.real_passed, (long long)c0.real_count,
                    c0.real_value);
    else
      std::snprintf(buf, sizeof buf, "none in the data");
    out << "| " << c0.name << " | " << buf << " |";
    for (const auto& r : reports) {
      const auto& c = r.cases[ci];
      std::snprintf(buf, sizeof buf, " %lld / %lld (median %.2f) | %s | ", (long long)c.passed, (long long)c.seeds,
                    c.value, c.mean_passed ? "pass" : "fail");
      out << buf;
      if (c.heldout_seeds)
        std::snprintf(buf, sizeof buf, "%lld / %lld ('%s') |", (long long)c.heldout_passed, (long long)c.heldout_seeds,
                      c.heldout_prompt.c_str());
      else
        std::snprintf(buf, sizeof buf, "n/a |");
      out << buf;
    }
    out << '\n';
  }
  out << "\nMovement and jerk of the single-action samples against the real segments of their label (ratio of "
         "means):\n\n| case |";
  for (const auto& r : reports) out << ' ' << r.label << ": movement | jerk |";
  out << "\n|---|";
  for (size_t i = 0; i < reports.size(); ++i) out << "---|---|";
  out << '\n';
  for (size_t ci = 0; ci < reports[0].cases.size(); ++ci) {
    if (suite[ci].actions.size() != 1 || reports[0].cases[ci].real_count == 0) continue;
    out << "| " << reports[0].cases[ci].name << " |";
    for (const auto& r : reports) {
      std::snprintf(buf, sizeof buf, " %.0f %% | %.2f |", 100 * r.cases[ci].amplitude_ratio, r.cases[ci].jerk_ratio);
      out << buf;
    }
    out << '\n';
  }
  out << '\n';
  for (const auto& r : reports) {
    int64_t with_real = 0, met = 0, met_heldout = 0, tilted = 0, samples = 0;
    std::vector<double> amp, jerk;
    for (const auto& c : r.cases) tilted += c.tilted, samples += c.seeds;
    for (const auto& c : r.cases) {
      if (c.real_count == 0 || c.real_passed * 2 < c.real_count) continue;  // the real segments mostly fail
      ++with_real;
      met += c.passed >= 3 * c.seeds / 5;
      met_heldout += c.heldout_seeds > 0 && c.heldout_passed >= 3 * c.heldout_seeds / 5;
    }
    for (size_t ci = 0; ci < r.cases.size(); ++ci)
      if (r.cases[ci].amplitude_ratio > 0)
        amp.push_back(r.cases[ci].amplitude_ratio), jerk.push_back(r.cases[ci].jerk_ratio);
    std::snprintf(buf, sizeof buf,
                  "%s: %lld of the %lld cases whose real segments mostly pass pass for >= 3 of 5 seeds (%lld with the "
                  "held-out paraphrase); movement median %.0f %% of real, jerk median %.2fx real; %lld of %lld "
                  "samples fall over (torso > %.0f degrees from vertical)\n",
                  r.label.c_str(), (long long)met, (long long)with_real, (long long)met_heldout, 100 * median(amp),
                  median(jerk), (long long)tilted, (long long)samples, kMaxTorsoTiltDeg);
    out << buf;
  }
  return out.str();
}

}  // namespace teach::eval
