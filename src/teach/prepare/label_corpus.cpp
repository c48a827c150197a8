#include "teach/prepare/label_corpus.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"

namespace teach::prepare {
namespace {

int64_t parse_frame(const std::string& s, const std::string& where) {
  try {
    size_t used = 0;
    const long long v = std::stoll(s, &used);
    if (used != s.size() || v < 0) throw std::invalid_argument("");
    return v;
  } catch (const std::exception&) {
    throw Error(where + ": '" + printable(s) + "' is not a frame number (an integer >= 0)");
  }
}

std::string column(const TsvRow& r, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (auto it = r.find(n); it != r.end() && !it->second.empty()) return it->second;
  return "";
}

using Ranges = std::vector<std::pair<Primitive, std::pair<int64_t, int64_t>>>;

// Adds one clip's frames [first, frames) to `a`. Human labels may overlap (BABEL labels a
// whole clip "stand" beside its actions): a frame agrees when ours is any of its human
// labels, and otherwise counts against the shortest human segment over it.
void add_agreement(Agreement& a, const Ranges& human, const Ranges& ours, int64_t first, int64_t frames) {
  std::vector<int> mine(size_t(frames), -1);
  for (const auto& [p, r] : ours)
    for (int64_t t = std::max<int64_t>(0, r.first); t < std::min(frames, r.second); ++t) mine[size_t(t)] = int(p);
  for (int64_t t = first; t < frames; ++t) {
    int best = -1;
    int64_t best_len = 0;
    bool agree = false;
    for (const auto& [p, r] : human) {
      if (t < r.first || t >= r.second) continue;
      ++a.human_frames[p];
      if (mine[size_t(t)] == int(p)) agree = true;
      if (best < 0 || r.second - r.first < best_len) best = int(p), best_len = r.second - r.first;
    }
    if (best < 0 || mine[size_t(t)] < 0) continue;
    const Primitive o = Primitive(mine[size_t(t)]);
    ++a.frames[{agree ? o : Primitive(best), o}];
  }
}

constexpr Primitive kAllPrimitives[] = {
    Primitive::stand, Primitive::walk,        Primitive::walk_backwards, Primitive::sidestep, Primitive::run,
    Primitive::turn,  Primitive::turn_around, Primitive::jump,           Primitive::squat,    Primitive::raise_arms,
    Primitive::wave,  Primitive::kick,        Primitive::transition,     Primitive::other};

double quantile_of(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

ClipSignalSummary summarize(const CorpusClip& clip, const MotionSignals& s) {
  ClipSignalSummary r;
  r.clip = clip.name, r.text = clip.text;
  const size_t T = s.speed.size();
  r.seconds = double(T) / clip.fps;
  r.speed_p10 = quantile_of(s.speed, 0.1), r.speed_p50 = quantile_of(s.speed, 0.5),
  r.speed_p90 = quantile_of(s.speed, 0.9);
  std::vector<double> rate;
  for (const double w : s.turn_rate) rate.push_back(std::abs(w));
  r.turn_rate_p99 = quantile_of(rate, 0.99);
  int64_t run = 0, best = 0;
  for (size_t t = 0; t < T; ++t) {
    r.pelvis_rise_max = std::max(r.pelvis_rise_max, -s.pelvis_drop[t]);
    r.pelvis_drop_max = std::max(r.pelvis_drop_max, s.pelvis_drop[t]);
    r.foot_max = std::max({r.foot_max, s.left_foot[t], s.right_foot[t]});
    r.wrist_over_head_max = std::max({r.wrist_over_head_max, s.left_wrist_over_head[t], s.right_wrist_over_head[t]});
    run = s.foot_height[t] > kLabelThresholds.airborne_m ? run + 1 : 0;
    best = std::max(best, run);
  }
  r.airborne_max_seconds = double(best) / clip.fps;
  return r;
}

}  // namespace

void write_signal_table(const std::filesystem::path& path, const std::vector<ClipSignalSummary>& rows) {
  std::ostringstream out;
  out << "clip\ttext\tseconds\tspeed_p10\tspeed_p50\tspeed_p90\tturn_rate_p99\tpelvis_rise_max\tpelvis_drop_max\t"
         "airborne_max_s\tfoot_max\twrist_over_head_max\n";
  char buf[256];
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "%.2f\t%.3f\t%.3f\t%.3f\t%.1f\t%.3f\t%.3f\t%.2f\t%.3f\t%.3f\n", r.seconds,
                  r.speed_p10, r.speed_p50, r.speed_p90, r.turn_rate_p99, r.pelvis_rise_max, r.pelvis_drop_max,
                  r.airborne_max_seconds, r.foot_max, r.wrist_over_head_max);
    out << r.clip << '\t' << r.text << '\t' << buf;
  }
  write_file_atomic(path, out.str());
}

std::map<std::string, std::vector<HumanRow>> read_human_labels(const std::filesystem::path& table) {
  const auto rows = read_tsv_rows(table, {}, {}, "human labels");
  std::map<std::string, std::vector<HumanRow>> out;
  std::map<std::string, std::vector<HumanRow>> seq;
  int line = 1;
  for (const auto& r : rows) {
    ++line;
    const std::string where = "human labels: " + table.string() + ": row " + std::to_string(line - 1);
    const std::string file = column(r, {"file", "bvh_file"}), label = column(r, {"text", "proc_label"});
    if (file.empty() || label.empty()) throw Error(where + ": needs a file (or bvh_file) and a text (or proc_label)");
    const std::string level = column(r, {"level"});
    HumanRow h{clip_name_of(file), 0, -1, label};
    if (level == "seq") {
      seq[h.clip].push_back(h);
      continue;
    }
    if (!level.empty() && level != "frame")
      throw Error(where + ": level must be frame or seq, got '" + printable(level) + "'");
    h.start_frame = parse_frame(column(r, {"start_frame"}), where);
    h.end_frame = parse_frame(column(r, {"end_frame"}), where);
    if (h.end_frame <= h.start_frame) throw Error(where + ": end_frame must be after start_frame");
    out[h.clip].push_back(h);
  }
  for (auto& [clip, v] : seq)
    if (!out.count(clip)) out[clip] = {v.front()};
  return out;
}

LabelCorpusResult label_corpus(const LabelCorpusOptions& opt) {
  LabelCorpusResult res;
  std::map<std::string, std::map<std::string, std::vector<HumanRow>>> tables;  // path -> clip -> rows
  for (const auto& p : opt.human) tables[p.string()] = read_human_labels(p);
  for (const auto& p : opt.checks) tables[p.string()] = read_human_labels(p);
  auto is_human = [&](const std::string& path) {
    return std::any_of(opt.human.begin(), opt.human.end(), [&](const auto& p) { return p.string() == path; });
  };
  for (const auto& [path, _] : tables) res.agreement[path], res.agreement_segmenter[path];

  for_each_corpus_clip(opt.corpus, res.report, [&](const CorpusClip& clip) {
    const double fps = clip.fps;
    const int64_t first = clip.first_frame, T = clip.motion.frames(), file_frames = first + T;
    const auto segs = segment_motion(clip.joints, fps);
    res.signals.push_back(summarize(clip, motion_signals(clip.joints, fps)));
    // A clip that is the mirror of another (the DeepMimic long walks) is labelled by its base text.
    const std::string text = identity_of(clip.name, clip.text).text;
    const auto merged = merge_with_clip_text(segs, T, text, fps);
    res.kinds[clip.name] = classify_clip_text(text);
    std::vector<CorpusSegment> ours;
    for (const auto& m : merged)
      ours.push_back({clip.name, clip.file, m.begin + first, m.end + first, m.label, m.source});
    // 30 fps frame of a human row's frame at the file's rate.
    const double to30 = clip.source_fps > 0 ? fps / clip.source_fps : 1.0;
    std::vector<CorpusSegment> replacement;
    for (const auto& [path, by_clip] : tables) {
      const auto it = by_clip.find(clip.name);
      if (it == by_clip.end()) continue;
      Ranges human, mine, raw;
      std::vector<CorpusSegment> hs;
      for (const auto& h : it->second) {
        const int64_t b = int64_t(std::llround(double(h.start_frame) * to30));
        const int64_t e =
            h.end_frame < 0 ? file_frames : std::min<int64_t>(file_frames, std::llround(double(h.end_frame) * to30));
        if (e <= b) continue;
        human.push_back({primitive_of(h.label), {b, e}});
        hs.push_back({clip.name, clip.file, b, e, h.label, LabelSource::human});
      }
      for (const auto& o : ours) mine.push_back({primitive_of(o.label), {o.begin, o.end}});
      for (const auto& g : segs) raw.push_back({g.primitive, {g.begin + first, g.end + first}});
      auto& a = res.agreement[path];
      auto& r = res.agreement_segmenter[path];
      a.fps = r.fps = fps;
      ++a.clips, ++r.clips;
      if (!is_human(path)) add_agreement(a, human, mine, first, file_frames);  // a human table's is itself
      add_agreement(r, human, raw, first, file_frames);
      if (is_human(path) && replacement.empty()) replacement = hs;
    }
    if (!replacement.empty()) {
      // Human segments over the part of the clip that is left after the T-pose; what they leave
      // uncovered is transition.
      std::sort(replacement.begin(), replacement.end(), [](const auto& x, const auto& y) { return x.begin < y.begin; });
      std::vector<CorpusSegment> tiled;
      int64_t at = first;
      for (auto h : replacement) {
        h.begin = std::max(h.begin, at);
        h.end = std::min(h.end, file_frames);
        if (h.end <= h.begin) continue;
        if (h.begin > at) tiled.push_back({clip.name, clip.file, at, h.begin, "transition", LabelSource::human});
        tiled.push_back(h);
        at = h.end;
      }
      if (at < file_frames) tiled.push_back({clip.name, clip.file, at, file_frames, "transition", LabelSource::human});
      ours = std::move(tiled);
    }
    res.segments.insert(res.segments.end(), ours.begin(), ours.end());
  });
  return res;
}

void write_segment_table(const std::filesystem::path& path, const std::vector<CorpusSegment>& segments) {
  std::ostringstream out;
  out << "# teach label: frame-level action labels (docs/LABELS.md); start/end: frames at 30 fps from the clip "
         "file's first frame, half-open\n";
  out << "clip\tfile\tstart\tend\tseconds\tlabel\tsource\n";
  for (const auto& s : segments) {
    char sec[32];
    std::snprintf(sec, sizeof sec, "%.2f", double(s.end - s.begin) / 30.0);
    out << s.clip << '\t' << s.file << '\t' << s.begin << '\t' << s.end << '\t' << sec << '\t' << s.label << '\t'
        << to_string(s.source) << '\n';
  }
  write_file_atomic(path, out.str());
}

std::vector<CorpusSegment> read_segment_table(const std::filesystem::path& path) {
  std::vector<CorpusSegment> out;
  int row = 0;
  for (const auto& r : read_tsv_rows(path, {"clip", "start", "end", "label", "source"},
                                     {"clip", "start", "end", "label", "source"}, "segments")) {
    ++row;
    const std::string where = "segments: " + path.string() + ": row " + std::to_string(row);
    CorpusSegment s;
    s.clip = r.at("clip");
    s.file = r.count("file") ? r.at("file") : "";
    s.begin = parse_frame(r.at("start"), where);
    s.end = parse_frame(r.at("end"), where);
    if (s.end <= s.begin) throw Error(where + ": end must be after start");
    s.label = r.at("label");
    const std::string& src = r.at("source");
    if (src == "segmenter")
      s.source = LabelSource::segmenter;
    else if (src == "clip text")
      s.source = LabelSource::clip_text;
    else if (src == "human")
      s.source = LabelSource::human;
    else
      throw Error(where + ": source must be segmenter, clip text or human, got '" + printable(src) + "'");
    if (!out.empty() && out.back().clip == s.clip && s.begin < out.back().end)
      throw Error(where + ": overlaps the clip's previous segment");
    out.push_back(std::move(s));
  }
  return out;
}

std::string agreement_markdown(const Agreement& a) {
  std::ostringstream out;
  char buf[256];
  auto sec = [&](int64_t frames) { return double(frames) / a.fps; };
  std::vector<Primitive> present;
  for (const Primitive p : kAllPrimitives) {
    bool any = a.human_frames.count(p) > 0;
    for (const auto& [k, n] : a.frames) any = any || k.second == p;
    if (any) present.push_back(p);
  }
  out << "| label | human seconds | segmenter seconds | precision | recall |\n|---|---|---|---|---|\n";
  for (const Primitive p : present) {
    int64_t tp = 0, ours = 0, human = 0;
    for (const auto& [k, n] : a.frames) {
      if (k.first == p && k.second == p) tp += n;
      if (k.second == p) ours += n;
    }
    if (const auto it = a.human_frames.find(p); it != a.human_frames.end()) human = it->second;
    auto pct = [](int64_t x, int64_t n) -> std::string {
      if (n == 0) return "n/a";
      char b[32];
      std::snprintf(b, sizeof b, "%.0f %%", 100.0 * double(x) / double(n));
      return b;
    };
    std::snprintf(buf, sizeof buf, "| %s | %.1f | %.1f | %s | %s |\n", std::string(to_string(p)).c_str(), sec(human),
                  sec(ours), pct(tp, ours).c_str(), pct(tp, human).c_str());
    out << buf;
  }
  out << "\nConfusion (seconds; rows: human label, columns: ours)\n\n| human \\ ours |";
  for (const Primitive p : present) out << ' ' << to_string(p) << " |";
  out << "\n|---|";
  for (size_t i = 0; i < present.size(); ++i) out << "---|";
  out << '\n';
  for (const Primitive h : present) {
    if (!a.human_frames.count(h)) continue;
    out << "| " << to_string(h) << " |";
    for (const Primitive o : present) {
      const auto it = a.frames.find({h, o});
      if (it == a.frames.end())
        out << " |";
      else {
        std::snprintf(buf, sizeof buf, " %.1f |", sec(it->second));
        out << buf;
      }
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace teach::prepare
