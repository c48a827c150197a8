#include "teach/prepare/prepare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "teach/body/fk.h"
#include "teach/body/foot_strikes.h"
#include "teach/body/mirror.h"
#include "teach/body/retime.h"
#include "teach/body/tpose.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/core/progress.h"
#include "teach/data/amass.h"
#include "teach/data/babel.h"
#include "teach/data/dataset_motion.h"
#include "teach/data/vocabulary.h"
#include "teach/features/normalization.h"
#include "teach/formats/bvh.h"
#include "teach/geometry/rotation.h"
#include "teach/prepare/label.h"
#include "teach/prepare/label_corpus.h"
#include "teach/text/mirror_text.h"
#include "teach/text/paraphrases.h"

namespace teach::prepare {
namespace {

// Appends a clip's motion to the dataset's arrays (float32 rot6d and translation).
void append_motion(data::Dataset& ds, const body::Motion& m) {
  for (const auto& R : m.rots)
    for (int k = 0; k < 6; ++k) ds.rot6d.push_back(float(R.m[k]));
  for (const auto& t : m.trans) ds.trans.insert(ds.trans.end(), {float(t.x), float(t.y), float(t.z)});
}

}  // namespace

std::vector<TsvRow> read_tsv_rows(const std::filesystem::path& path, std::initializer_list<const char*> required,
                                  std::initializer_list<const char*> nonempty, const std::string& what) {
  std::istringstream in(read_input(path, InputKind::label_table));
  std::vector<std::string> header;
  std::vector<TsvRow> rows;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, '\t');) cols.push_back(c);
    if (header.empty()) {
      header = cols;
      for (const char* need : required)
        if (std::find(header.begin(), header.end(), need) == header.end())
          throw Error(what + ": " + path.string() + ": the header has no '" + need + "' column");
      continue;
    }
    if (cols.size() > header.size())
      throw Error(what + ": " + path.string() + ":" + std::to_string(lineno) + ": more columns than the header");
    TsvRow r;
    for (size_t i = 0; i < cols.size(); ++i) r[header[i]] = cols[i];
    for (const char* need : nonempty)
      if (r[need].empty())
        throw Error(what + ": " + path.string() + ":" + std::to_string(lineno) + ": empty " + need + " column");
    rows.push_back(std::move(r));
  }
  if (header.empty()) throw Error(what + ": " + path.string() + ": empty file");
  return rows;
}

std::string clip_name_of(const std::string& file) {
  std::string n = file;
  if (n.rfind("bvh/", 0) == 0) n = n.substr(4);
  if (n.size() > 4 && n.substr(n.size() - 4) == ".bvh") n.resize(n.size() - 4);
  return n;
}

ClipIdentity identity_of(const std::string& name, const std::string& text) {
  static const std::string kTextMark = " (mirrored)", kFileMark = "_mirror";
  ClipIdentity id{text, name, false};
  if (text.size() > kTextMark.size() && text.ends_with(kTextMark)) {
    // The base clip's text, mirrored as the motion is ("turn left" of the base turns right here).
    id.text = text::mirror_text(text.substr(0, text.size() - kTextMark.size()));
    id.is_mirror = true;
    if (name.ends_with(kFileMark)) id.split_key = name.substr(0, name.size() - kFileMark.size());
  }
  return id;
}

std::vector<int64_t> window_cuts(int64_t frames, const std::string& seed_name, int window_min, int window_max,
                                 std::span<const int64_t> anchors) {
  const int64_t hi = std::min<int64_t>(window_max, frames / 2);
  const int64_t lo = std::min<int64_t>(window_min, std::max<int64_t>(kMinActionFrames, 2 * hi / 3));
  std::vector<int64_t> cuts = {0};
  if (hi < kMinActionFrames) return cuts;
  std::mt19937_64 rng(data::fnv1a64(seed_name.data(), seed_name.size()));
  std::uniform_int_distribution<int64_t> len(lo, hi);
  // The anchors in [from, to], as an index range of the sorted anchors.
  auto in_range = [&](int64_t from, int64_t to) {
    const auto b = std::lower_bound(anchors.begin(), anchors.end(), from);
    return std::pair{b, std::upper_bound(b, anchors.end(), to)};
  };
  if (const auto [b, e] = in_range(0, hi - 1); b != e) cuts[0] = *b;
  while (true) {
    int64_t next = 0;
    if (const auto [b, e] = in_range(cuts.back() + lo, cuts.back() + hi); b != e) {
      std::uniform_int_distribution<int64_t> pick(0, int64_t(e - b) - 1);
      next = *(b + pick(rng));
    } else {
      next = cuts.back() + len(rng);
    }
    if (next > frames) break;
    cuts.push_back(next);
  }
  if (frames - cuts.back() >= lo) cuts.push_back(frames);
  // A short clip whose anchored windows hold no pair keeps the plain ones: every text that had
  // training pairs keeps them.
  if (cuts.size() < 3 && !anchors.empty()) return window_cuts(frames, seed_name, window_min, window_max);
  return cuts;
}

namespace {

// One stretch of a retargeted clip that becomes a dataset clip: the whole clip, or its
// training head / held-out tail under SplitBy::time; plain or mirrored.
struct ClipPart {
  std::string name;
  int64_t begin = 0, frames = 0;
  bool val = false;
};

std::vector<ClipPart> split_parts(const std::string& name, const std::string& split_key, int64_t frames,
                                  const BvhCorpusOptions& opt) {
  if (opt.split == SplitBy::clip) return {{name, 0, frames, data::split_is_val(split_key, opt.val_percent)}};
  // The held-out tail must hold a pair (two 15-frame windows) and leave one for training;
  // shorter clips train whole.
  const int64_t tail = frames * opt.val_percent / 100;
  if (tail < 2 * kMinActionFrames || frames - tail < 2 * kMinActionFrames) return {{name, 0, frames, false}};
  return {{name, 0, frames - tail, false}, {name + "#heldout", frames - tail, tail, true}};
}

// The window pairs of one text over frames [begin, end) of dataset clip `clip` (whose motion is
// `piece`): consecutive windows (window_cuts), cut at the left foot's strikes where asked.
void add_window_pairs(data::Dataset& ds, int32_t clip, const body::Motion& piece, int64_t begin, int64_t end,
                      const std::string& text, const std::string& seed_name, const BvhCorpusOptions& opt) {
  std::vector<int64_t> anchors;
  if (opt.window_start == WindowStart::left_foot_strike) {
    const auto sub = piece.slice(begin, end - begin);
    anchors = body::foot_strikes(body::forward_kinematics(sub.rots, sub.trans), body::kLeftFoot, ds.fps);
  }
  const auto cuts = window_cuts(end - begin, seed_name, opt.window_min, opt.window_max, anchors);
  for (size_t k = 0; k + 2 < cuts.size(); ++k)
    ds.pairs.push_back({clip, begin + cuts[k], begin + cuts[k + 1], begin + cuts[k + 1], begin + cuts[k + 2], text,
                        text, false, data::PairSource::window});
}

void add_clip(data::Dataset& ds, const ClipPart& part, const std::string& text, const std::string& source,
              const body::Motion& motion, const std::vector<LabelledRange>& labels, const BvhCorpusOptions& opt) {
  const int32_t clip = int32_t(ds.clips.size());
  ds.clips.push_back({part.name, text, source, ds.total_frames(), part.frames, part.val});
  const auto piece = motion.slice(part.begin, part.frames);
  append_motion(ds, piece);
  if (labels.empty()) {
    ds.segments.push_back({clip, 0, part.frames, text});
    add_window_pairs(ds, clip, piece, 0, part.frames, text, part.name, opt);
    return;
  }
  // Frame-level labels: a segment and window pairs per labelled range, and pairs of
  // consecutive, differently labelled ranges by BABEL's rules (transition to the second).
  const auto ranges = widen_events(labels, opt.event_frames);
  std::vector<data::BabelSegment> babel;
  for (size_t i = 0; i < ranges.size(); ++i) {
    const auto& r = ranges[i];
    babel.push_back({r.begin, r.end, r.label});
    if (r.label == "transition") continue;
    ds.segments.push_back({clip, r.begin, r.end, r.label});
    // An event of at most window_max frames is one whole action: windows of a part of it would
    // teach its label as a fragment at any phase (a third of a turn, the landing of a jump).
    // Longer ones hold repetitions (the exercise clips' squats), whose windows hold one each.
    if (!is_event_label(r.label) || r.end - r.begin > opt.window_max)
      add_window_pairs(ds, clip, piece, r.begin, r.end, r.label, part.name + "#" + std::to_string(i), opt);
  }
  std::mt19937_64 rng(data::fnv1a64(part.name.data(), part.name.size()) ^ 0xAC7104ull);
  for (const auto& p : data::segment_pairs(part.name, babel)) {
    // Each side cut to a length users ask for (window_min..window_max): A's last frames before
    // B, B's (with its transition) first; a short event stays whole (its take-off and landing
    // both belong to it), as it has no windows of its own.
    std::uniform_int_distribution<int64_t> len(opt.window_min, opt.window_max);
    const int64_t la = len(rng), lb = len(rng);
    auto whole = [&](const std::string& label, int64_t frames) {
      return is_event_label(label) && frames <= opt.window_max;
    };
    const int64_t a_begin = whole(p.text_a, p.a.length()) ? p.a.begin : std::max(p.a.begin, p.a.end - la);
    const int64_t b_end =
        whole(p.text_b, p.b.end - p.transition.begin) ? p.b.end : std::min(p.b.end, p.transition.begin + lb);
    if (p.a.end - a_begin < kMinActionFrames || b_end - p.b.begin < 1 || b_end - p.transition.begin < kMinActionFrames)
      continue;
    ds.pairs.push_back({clip, a_begin, p.transition.begin, p.b.begin, b_end, p.text_a, p.text_b, p.from_transition,
                        data::PairSource::action_change});
  }
}

// A clip's labelled ranges (clip frames) within a part, in the part's frames.
std::vector<LabelledRange> part_labels(const std::vector<LabelledRange>& labels, const ClipPart& part) {
  std::vector<LabelledRange> out;
  for (const auto& r : labels) {
    const int64_t b = std::max(r.begin, part.begin) - part.begin,
                  e = std::min(r.end, part.begin + part.frames) - part.begin;
    if (e > b) out.push_back({b, e, r.label});
  }
  return out;
}

// The parts of a clip named `base` (split_parts), renamed to `name` + their suffix, then their
// training parts at each of opt.speeds, named "<name>~x<speed>" (labels retimed with them).
void add_versions(data::Dataset& ds, const std::string& base, const std::string& name,
                  const std::vector<ClipPart>& parts, const std::string& text, const std::string& source,
                  const body::Motion& motion, const std::vector<LabelledRange>& labels, const BvhCorpusOptions& opt) {
  for (auto part : parts) {
    part.name = name + part.name.substr(base.size());
    add_clip(ds, part, text, source, motion, part_labels(labels, part), opt);
  }
  for (const double speed : opt.speeds) {
    char tag[32];
    std::snprintf(tag, sizeof tag, "~x%g", speed);
    for (const auto& part : parts) {
      if (part.val) continue;
      const auto retimed = body::retime_motion(motion.slice(part.begin, part.frames), speed);
      std::vector<LabelledRange> re;
      for (auto r : part_labels(labels, part)) {
        r.begin = std::min(retimed.frames(), int64_t(std::llround(double(r.begin) / speed)));
        r.end = std::min(retimed.frames(), int64_t(std::llround(double(r.end) / speed)));
        if (r.end > r.begin) re.push_back(r);
      }
      add_clip(ds, {name + tag, 0, retimed.frames(), false}, text, source, retimed, re, opt);
    }
  }
}

// Pair weights so that the training draws follow opt.balance by the second action's primitive
// (label.h primitive_of; every clip text that is no primitive counts as `other`).
void balance_pairs(data::Dataset& ds, const BvhCorpusOptions& opt) {
  std::map<Primitive, int64_t> count;
  for (const auto& p : ds.pairs)
    if (!ds.clips[size_t(p.clip)].val) ++count[primitive_of(p.text_b)];
  int64_t total = 0;
  for (const auto& [g, n] : count) total += n;
  if (total == 0) return;
  // Shares: standing capped, every group raised to the floor, the rest in proportion.
  std::map<Primitive, double> share;
  for (const auto& [g, n] : count) share[g] = double(n) / double(total);
  std::set<Primitive> fixed;  // groups held at the cap or the floor
  for (int round = 0; round < 16; ++round) {
    double fixed_sum = 0;
    for (auto& [g, v] : share) {
      if (g == Primitive::stand && v > opt.balance.stand_max_share) v = opt.balance.stand_max_share, fixed.insert(g);
      if (v < opt.balance.min_share) v = opt.balance.min_share, fixed.insert(g);
      if (fixed.count(g)) fixed_sum += v;
    }
    double free_natural = 0;
    for (const auto& [g, n] : count)
      if (!fixed.count(g)) free_natural += double(n);
    if (free_natural == 0) break;
    for (auto& [g, v] : share)
      if (!fixed.count(g)) v = (1.0 - fixed_sum) * double(count[g]) / free_natural;
  }
  double norm = 0;
  for (const auto& [g, v] : share) norm += v;
  for (auto& p : ds.pairs) {
    if (ds.clips[size_t(p.clip)].val) continue;
    const Primitive g = primitive_of(p.text_b);
    p.weight = share[g] / norm / double(count[g]) * double(total);  // mean weight 1
  }
  nlohmann::json shares = nlohmann::json::object();
  for (const auto& [g, v] : share) shares[std::string(to_string(g))] = {{"pairs", count[g]}, {"share", v / norm}};
  ds.meta["balance"] = {{"stand_max_share", opt.balance.stand_max_share},
                        {"min_share", opt.balance.min_share},
                        {"by_second_action", shares}};
}

}  // namespace

bool is_event_label(const std::string& label) {
  switch (primitive_of(label)) {
    case Primitive::turn:
    case Primitive::turn_around:
    case Primitive::jump:
    case Primitive::squat:
    case Primitive::raise_arms:
    case Primitive::wave:
    case Primitive::kick:
      return true;
    default:
      return false;
  }
}

std::vector<LabelledRange> widen_events(std::vector<LabelledRange> r, int64_t min_frames) {
  const auto is_event = is_event_label;
  for (size_t i = 0; i < r.size(); ++i) {
    if (!is_event(r[i].label)) continue;
    int64_t need = min_frames - (r[i].end - r[i].begin);
    if (need <= 0) continue;
    // Half before (its lead-in), half after (its settle), from neighbours that are no events;
    // what one side cannot give, the other.
    auto room = [&](size_t j) { return (j < r.size() && !is_event(r[j].label)) ? r[j].end - r[j].begin - 1 : 0; };
    const int64_t before = i > 0 ? room(i - 1) : 0, after = room(i + 1);
    int64_t take_b = std::min(before, need / 2), take_a = std::min(after, need - take_b);
    take_b = std::min(before, need - take_a);
    if (take_b > 0) r[i - 1].end -= take_b, r[i].begin -= take_b;
    if (take_a > 0) r[i + 1].begin += take_a, r[i].end += take_a;
  }
  std::erase_if(r, [](const LabelledRange& x) { return x.end <= x.begin; });
  return r;
}

void for_each_corpus_clip(const BvhCorpusOptions& opt, std::vector<ClipReport>& report,
                          const std::function<void(const CorpusClip&)>& use) {
  if (opt.labels.empty()) throw Error("prepare: no labels table given");
  struct Entry {
    TsvRow row;
    std::filesystem::path root;  // the table's folder: its file paths are relative to it
  };
  std::vector<Entry> entries;
  for (const auto& table : opt.labels)
    for (auto& row : read_tsv_rows(table, {"file", "rig", "text"}, {"file"}, "labels"))
      entries.push_back({std::move(row), table.parent_path()});
  std::map<std::string, prepare::RigMap> maps;
  std::map<std::string, std::string> seen;  // clip name -> its row's file
  Progress bar("prepare", int64_t(entries.size()));
  int64_t done = 0;
  for (const auto& [row, root] : entries) {
    ClipReport rep;
    rep.name = clip_name_of(row.at("file"));
    rep.rig = row.at("rig");
    bar.update(done++, rep.name);
    const auto file = root / row.at("file");
    if (auto [it, fresh] = seen.emplace(rep.name, file.string()); !fresh)
      throw Error("prepare: two clips are named '" + rep.name + "' (" + it->second + " and " + file.string() +
                  "): clip names must be unique across the labels tables");
    if (!maps.count(rep.rig)) {
      const auto p = opt.rigs_dir / (rep.rig + ".json");
      if (!std::filesystem::exists(p))
        throw Error("prepare: no rig map for rig '" + rep.rig + "' (expected " + p.string() + ")");
      maps[rep.rig] = prepare::load_rig_map(p);
    }
    // A file that cannot be read at all (missing, not a regular file, over the limit, not text)
    // stops the run: the corpus is broken. One that reads but does not parse or retarget well
    // is dropped with its reason.
    const std::string text = read_input(file, InputKind::bvh);
    CorpusClip clip;
    try {
      const auto bvh = formats::parse_bvh(text, file.string());
      auto r = prepare::retarget_bvh(bvh, maps[rep.rig], opt.retarget);
      if (opt.trim_tpose) {
        const int64_t tpose = body::leading_tpose_frames(r.joints), rest = r.motion.frames() - tpose;
        // As retarget_bvh refuses clips under 0.5 s, so what is left after the T-pose.
        if (rest < int64_t(std::lround(0.5 * opt.retarget.target_fps)))
          throw Error("only " + std::to_string(rest) + " frames are left after its leading T-pose");
        if (tpose) {
          r.motion = r.motion.slice(tpose, rest);
          r.joints.erase(r.joints.begin(), r.joints.begin() + tpose * body::kNumJoints);
        }
        rep.tpose_frames = tpose;
      }
      rep.frames = r.motion.frames();
      rep.quality = r.quality;
      if (r.quality.bone_mean_deg >= opt.max_bone_deg)
        rep.reason = "bone-direction error over the limit";
      else if (r.quality.root_error_m >= opt.max_root_m)
        rep.reason = "root error over the limit";
      if (rep.reason.empty()) {
        rep.kept = true;
        clip.name = rep.name;
        clip.file = row.at("file");
        clip.table_dir = root;
        clip.rig = rep.rig;
        clip.text = row.count("text") ? row.at("text") : "";
        clip.source_fps = bvh.frame_time > 0 ? 1.0 / bvh.frame_time : 0;
        clip.first_frame = rep.tpose_frames;
        clip.fps = r.fps;
        clip.motion = std::move(r.motion);
        clip.joints = std::move(r.joints);
      }
    } catch (const Error& e) {
      rep.reason = e.what();
    }
    report.push_back(rep);
    if (rep.kept) use(clip);
  }
  bar.finish();
}

data::Dataset prepare_bvh_corpus(const BvhCorpusOptions& opt, std::vector<ClipReport>& report) {
  // Before any clip is read (retime_motion's own refusal would only skip every clip). Each speed
  // names its clips "~x<speed>": a repeated speed, or 1 (the clip itself), would add the same
  // motion twice.
  for (size_t i = 0; i < opt.speeds.size(); ++i) {
    const double v = opt.speeds[i];
    body::check_retime_speed(v, "prepare: --speed");
    if (v == 1 || std::find(opt.speeds.begin(), opt.speeds.begin() + i, v) != opt.speeds.begin() + i)
      throw Error("prepare: each --speed must be other than 1 and given once, got " + std::to_string(v));
  }
  // Frame-level labels by clip, in the frames of the clip file (30 fps).
  std::map<std::string, std::vector<LabelledRange>> labelled;
  if (!opt.segments.empty())
    for (const auto& s : read_segment_table(opt.segments)) labelled[s.clip].push_back({s.begin, s.end, s.label});
  int64_t clips_labelled = 0;
  data::Dataset ds;
  for_each_corpus_clip(opt, report, [&](const CorpusClip& clip) {
    const auto id = identity_of(clip.name, clip.text);
    const auto parts = split_parts(clip.name, id.split_key, clip.motion.frames(), opt);
    // The table counts from the file's first frame; the motion starts after its T-pose.
    std::vector<LabelledRange> labels;
    if (const auto it = labelled.find(clip.name); it != labelled.end()) {
      ++clips_labelled;
      for (auto r : it->second) {
        r.begin = std::max<int64_t>(0, r.begin - clip.first_frame);
        r.end = std::min(clip.motion.frames(), r.end - clip.first_frame);
        if (r.end > r.begin) labels.push_back(r);
      }
    }
    add_versions(ds, clip.name, clip.name, parts, id.text, clip.rig, clip.motion, labels, opt);
    // A clip that is a mirror already has its mirror (the base clip) in the corpus.
    if (opt.mirror && !id.is_mirror) {
      for (auto& r : labels) r.label = text::mirror_text(r.label);
      add_versions(ds, clip.name, clip.name + "~mirrored", parts, text::mirror_text(id.text), clip.rig,
                   body::mirror_motion(clip.motion), labels, opt);
    }
  });
  if (!opt.segments.empty()) {
    ds.meta["segments"] = {
        {"table", opt.segments.filename().string()}, {"clips", clips_labelled}, {"event_frames", opt.event_frames}};
    balance_pairs(ds, opt);
  }
  if (!opt.paraphrases.empty())
    ds.meta["paraphrases"] = data::training_paraphrases(text::load_paraphrases(opt.paraphrases), ds);
  if (ds.clips.empty()) throw Error("prepare: no clip of the labels tables could be used");
  ds.meta["split"] = opt.split == SplitBy::time ? "time" : "clip";
  ds.meta["mirrored"] = opt.mirror;
  if (!opt.speeds.empty()) ds.meta["speeds"] = opt.speeds;
  compute_statistics(ds);
  return ds;
}

data::Dataset prepare_babel_amass(const BabelAmassOptions& opt, BabelReport& report) {
  data::Dataset ds;
  for (const auto& [path, val] : {std::pair{opt.babel_train, false}, std::pair{opt.babel_val, true}}) {
    if (path.empty()) continue;
    const auto babel = data::load_babel(path);
    Progress bar(val ? "prepare val" : "prepare train", int64_t(babel.sequences.size()));
    int64_t done = 0;
    for (const auto& seq : babel.sequences) {
      bar.update(done++);
      ++report.sequences;
      if (!seq.frame_ann) continue;
      ++report.with_frame_labels;
      const auto file = opt.amass_dir / seq.feat_p;
      if (!std::filesystem::exists(file)) {
        ++report.missing_amass;
        continue;
      }
      const auto clip = data::load_amass(file);
      const auto idx = data::resample_indices(clip.frames, clip.fps);
      const int64_t T = int64_t(idx.size());
      body::Motion m;
      for (int64_t i = 0; i < T; ++i) {
        const int64_t f = idx[i];
        for (int j = 0; j < body::kNumJoints; ++j) {
          const double* aa = &clip.poses[size_t(f * clip.pose_dim + j * 3)];
          m.rots.push_back(geometry::axis_angle_to_matrix({aa[0], aa[1], aa[2]}));
        }
        m.trans.push_back({clip.trans[size_t(f * 3)], clip.trans[size_t(f * 3 + 1)], clip.trans[size_t(f * 3 + 2)]});
      }
      const int32_t c = int32_t(ds.clips.size());
      ds.clips.push_back({"babel/" + seq.sid, "", "babel-amass", ds.total_frames(), T, val});
      append_motion(ds, m);
      for (const auto& s : data::frame_segments(seq, T))
        if (!data::is_pose_label(s.text)) ds.segments.push_back({c, s.start, s.end, s.text});
      for (const auto& p : data::sequence_pairs(seq, T)) {
        if (!data::accepted(p, val ? data::kEvalLimits : data::kTrainLimits)) continue;
        ds.pairs.push_back(
            {c, p.a.begin, p.transition.begin, p.b.begin, p.b.end, p.text_a, p.text_b, p.from_transition});
        ++report.pairs;
      }
      ++report.clips;
    }
    bar.finish();
  }
  if (ds.clips.empty())
    throw Error("prepare: no BABEL sequence with frame labels has its AMASS file under " + opt.amass_dir.string());
  compute_statistics(ds);
  return ds;
}

void compute_statistics(data::Dataset& ds) {
  const auto norm = data::pair_statistics(ds);
  ds.mean = norm.mean();
  ds.std = norm.std();
}

}  // namespace teach::prepare
