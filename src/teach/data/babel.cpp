#include "teach/data/babel.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <sstream>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"

namespace teach::data {

namespace {

// ordered_json keeps the file's sequence order.
using Json = nlohmann::ordered_json;

// Limits far beyond real data (BABEL val: dur <= 208 s, <= 83 frame labels, <= 77 pairs per
// sequence) that stop absurd input before it costs memory or time.
constexpr double kMaxSeconds = 24.0 * 3600.0;
constexpr size_t kMaxLabels = 1000;
constexpr size_t kMaxPairsPerSequence = 100000;

// Keeps messages on one line whatever the file contains.
std::string printable(const std::string& s) {
  std::string out;
  for (char c : s.substr(0, 80)) out += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? '?' : c;
  if (s.size() > 80) out += "...";
  return out;
}

std::string describe(const Json& v) {
  if (v.is_string()) return "a string";
  if (v.is_object()) return "an object";
  if (v.is_array()) return "an array";
  if (v.is_null()) return "null";
  return printable(v.dump());
}

// Where a problem is, for the message: "babel: FILE: sequence SID: FIELD ...".
struct Where {
  const std::string& file;
  std::string sid;

  [[noreturn]] void fail(const std::string& what) const {
    std::string msg = "babel: " + printable(file) + ": ";
    if (!sid.empty()) msg += "sequence " + printable(sid) + ": ";
    throw Error(msg + what);
  }
};

const Json* member(const Json& obj, const char* key) {
  auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

std::string required_string(const Json& obj, const char* key, const std::string& field, const Where& w) {
  const Json* v = member(obj, key);
  if (!v) w.fail(field + " is missing");
  if (!v->is_string()) w.fail(field + " is not a string (got " + describe(*v) + ")");
  return v->get<std::string>();
}

std::string optional_string(const Json& obj, const char* key, const std::string& field, const Where& w) {
  const Json* v = member(obj, key);
  if (!v || v->is_null()) return {};
  if (!v->is_string()) w.fail(field + " is not a string (got " + describe(*v) + ")");
  return v->get<std::string>();
}

double seconds(const Json& v, const std::string& field, const Where& w) {
  if (!v.is_number()) w.fail(field + " is not a number (got " + describe(v) + ")");
  double t = v.get<double>();
  if (!std::isfinite(t) || t < 0) w.fail(field + " is " + printable(v.dump()) + ", not a time >= 0");
  if (t > kMaxSeconds) w.fail(field + " is " + printable(v.dump()) + " s, more than 24 hours");
  return t;
}

std::optional<double> optional_seconds(const Json& obj, const char* key, const std::string& field, const Where& w) {
  const Json* v = member(obj, key);
  if (!v || v->is_null()) return std::nullopt;
  return seconds(*v, field, w);
}

BabelLabel parse_label(const Json& j, const std::string& field, bool need_times, const Where& w) {
  if (!j.is_object()) w.fail(field + " is not an object (got " + describe(j) + ")");
  BabelLabel label;
  label.proc_label = required_string(j, "proc_label", field + ".proc_label", w);
  label.raw_label = optional_string(j, "raw_label", field + ".raw_label", w);
  if (const Json* cats = member(j, "act_cat"); cats && !cats->is_null()) {
    if (!cats->is_array()) w.fail(field + ".act_cat is not a list (got " + describe(*cats) + ")");
    for (size_t i = 0; i < cats->size(); ++i) {
      const Json& c = (*cats)[i];
      if (!c.is_string())
        w.fail(field + ".act_cat[" + std::to_string(i) + "] is not a string (got " + describe(c) + ")");
      label.act_cat.push_back(c.get<std::string>());
    }
  }
  label.start_t = optional_seconds(j, "start_t", field + ".start_t", w);
  label.end_t = optional_seconds(j, "end_t", field + ".end_t", w);
  if (need_times && !label.start_t) w.fail(field + ".start_t is missing");
  if (need_times && !label.end_t) w.fail(field + ".end_t is missing");
  if (label.start_t && label.end_t && *label.end_t < *label.start_t) {
    std::ostringstream os;
    os << field << ".end_t " << *label.end_t << " is before start_t " << *label.start_t;
    w.fail(os.str());
  }
  return label;
}

std::optional<std::vector<BabelLabel>> parse_annotation(const Json& seq, const char* key, bool need_times,
                                                        const Where& w) {
  const Json* ann = member(seq, key);
  if (!ann || ann->is_null()) return std::nullopt;
  const std::string name = key;
  if (!ann->is_object()) w.fail(name + " is not an object (got " + describe(*ann) + ")");
  const Json* labels = member(*ann, "labels");
  if (!labels) w.fail(name + ".labels is missing");
  if (!labels->is_array()) w.fail(name + ".labels is not a list (got " + describe(*labels) + ")");
  if (labels->size() > kMaxLabels)
    w.fail(name + ".labels has " + std::to_string(labels->size()) + " entries, more than " +
           std::to_string(kMaxLabels));
  std::vector<BabelLabel> out;
  out.reserve(labels->size());
  for (size_t i = 0; i < labels->size(); ++i)
    out.push_back(parse_label((*labels)[i], name + ".labels[" + std::to_string(i) + "]", need_times, w));
  return out;
}

BabelSequence parse_sequence(const std::string& key, const Json& j, const Where& w) {
  if (key.empty()) w.fail("empty sequence id");
  if (!j.is_object()) w.fail("not an object (got " + describe(j) + ")");
  if (const Json* sid = member(j, "babel_sid"); sid && !sid->is_null()) {
    if (!sid->is_number_integer()) w.fail("babel_sid is not an integer (got " + describe(*sid) + ")");
    if (sid->dump() != key) w.fail("babel_sid " + printable(sid->dump()) + " differs from the key");
  }
  BabelSequence seq;
  seq.sid = key;
  seq.feat_p = required_string(j, "feat_p", "feat_p", w);
  if (seq.feat_p.empty()) w.fail("feat_p is empty");
  const Json* dur = member(j, "dur");
  if (!dur) w.fail("dur is missing");
  seq.dur = seconds(*dur, "dur", w);
  seq.seq_ann = parse_annotation(j, "seq_ann", false, w);
  seq.frame_ann = parse_annotation(j, "frame_ann", true, w);
  return seq;
}

// Python's int() of a non-negative double: truncation, as the released code converts times.
int64_t frames_at_30fps(double seconds) { return static_cast<int64_t>(seconds * kBabelFps); }

bool within(int64_t n, const LengthLimits& lim) { return n >= lim.min_frames && n <= lim.max_frames; }

// A distinct segment range of step 3 with the text it carries.
struct Node {
  int64_t l, r;
  std::string text;
};

// Step 6 for a pair whose two actions overlap: A = [a_s, cut], B = [cut + 1, b_e).
// cut = int(a_e + over / 2) in the released code (float division, then truncation);
// 2 * a_e + over is an integer, and C++ integer division truncates as int() does.
void split_at(BabelPair& p, int64_t a_s, int64_t a_e, int64_t over, int64_t b_e) {
  const int64_t cut = (2 * a_e + over) / 2;
  p.a = {a_s, cut + 1};
  p.transition = {cut + 1, cut + 1};
  p.b = {cut + 1, b_e};
}

}  // namespace

const BabelSequence* BabelFile::find(const std::string& sid) const {
  auto it = index.find(sid);
  return it == index.end() ? nullptr : &sequences[it->second];
}

BabelFile parse_babel(const std::string& json_text, const std::string& name_for_errors) {
  const Where top{name_for_errors, {}};
  Json root;
  try {
    root = Json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    top.fail(std::string("invalid JSON: ") + printable(e.what()));
  }
  if (!root.is_object()) top.fail("the top level is not an object keyed by sequence id (got " + describe(root) + ")");
  BabelFile file;
  file.sequences.reserve(root.size());
  for (const auto& [key, value] : root.items()) {
    const Where w{name_for_errors, key};
    file.index.emplace(key, file.sequences.size());
    file.sequences.push_back(parse_sequence(key, value, w));
  }
  return file;
}

BabelFile load_babel(const std::filesystem::path& path) {
  return parse_babel(read_input(path, InputKind::babel_json), path.string());
}

std::vector<BabelSegment> frame_segments(const BabelSequence& seq, int64_t seqlen) {
  std::vector<BabelSegment> segs;
  if (!seq.frame_ann) return segs;
  for (const BabelLabel& label : *seq.frame_ann) {
    if (!label.start_t || !label.end_t)
      throw Error("babel: sequence " + printable(seq.sid) + ": a frame label has no start_t or end_t");
    segs.push_back(
        {frames_at_30fps(*label.start_t), std::min(frames_at_30fps(*label.end_t), seqlen), label.proc_label});
  }
  // Stable: equal ranges stay in file order, as Python's sort of (range, index) keeps them.
  std::stable_sort(segs.begin(), segs.end(), [](const BabelSegment& x, const BabelSegment& y) {
    return x.start != y.start ? x.start < y.start : x.end < y.end;
  });
  return segs;
}

bool is_pose_label(const std::string& text) {
  static const std::set<std::string> kPoses = {"t-pose", "a-pose", "t pose", "a pose", "tpose", "apose"};
  return kPoses.count(text) > 0;
}

std::vector<BabelPair> sequence_pairs(const BabelSequence& seq, int64_t seqlen) {
  return segment_pairs(seq.sid, frame_segments(seq, seqlen));
}

std::vector<BabelPair> segment_pairs(const std::string& sid, std::vector<BabelSegment> segments) {
  std::stable_sort(segments.begin(), segments.end(), [](const auto& a, const auto& b) {
    return std::pair{a.start, a.end} < std::pair{b.start, b.end};
  });
  // Step 2, and identical ranges merged (they are sorted next to each other).
  std::vector<Node> nodes;
  for (BabelSegment& s : segments) {
    if (is_pose_label(s.text)) continue;
    if (!nodes.empty() && nodes.back().l == s.start && nodes.back().r == s.end)
      nodes.back().text = std::move(s.text);
    else
      nodes.push_back({s.start, s.end, std::move(s.text)});
  }
  auto is_before = [&](const Node& s, const Node& seg) { return s.l < seg.l && s.r < seg.r && s.r >= seg.l; };
  auto is_after = [&](const Node& s, const Node& seg) { return s.l > seg.l && s.l <= seg.r && s.r > seg.r; };
  auto is_transition = [](const Node& n) { return n.text == "transition"; };

  std::vector<BabelPair> pairs;
  std::set<std::array<size_t, 3>> seen;  // (a, transition or npos, b): nodes are distinct ranges
  constexpr size_t kNone = static_cast<size_t>(-1);
  auto add = [&](size_t ia, size_t it, size_t ib) {
    if (!seen.insert({ia, it, ib}).second) return;
    if (pairs.size() >= kMaxPairsPerSequence)
      throw Error("babel: sequence " + printable(sid) + ": more than " + std::to_string(kMaxPairsPerSequence) +
                  " pairs");
    const Node& a = nodes[ia];
    const Node& b = nodes[ib];
    BabelPair p;
    p.sid = sid;
    p.text_a = a.text;
    p.text_b = b.text;
    p.from_transition = it != kNone;
    if (it == kNone) {
      split_at(p, a.l, a.r, a.r - b.l, b.r);
    } else if (a.r < b.l) {
      // The transition's first frame closes A; its remaining frames precede B.
      const int64_t t_s = nodes[it].l;
      p.a = {a.l, t_s + 1};
      p.transition = {t_s + 1, b.l};
      p.b = {b.l, b.r};
    } else {
      // Overlapping triplet: here the released code takes over = b_s - a_e, the overlap's middle.
      split_at(p, a.l, a.r, b.l - a.r, b.r);
    }
    pairs.push_back(std::move(p));
  };

  for (size_t i = 0; i < nodes.size(); ++i) {
    const Node& seg = nodes[i];
    std::vector<size_t> before, after;
    for (size_t j = 0; j < nodes.size(); ++j) {
      if (is_before(nodes[j], seg)) before.push_back(j);
      if (is_after(nodes[j], seg)) after.push_back(j);
    }
    if (is_transition(seg)) {
      if (seg.l == 0) continue;
      for (size_t ia : before)
        for (size_t ib : after) add(ia, i, ib);
    } else {
      for (size_t ia : before)
        if (!is_transition(nodes[ia])) add(ia, kNone, i);
      for (size_t ib : after)
        if (!is_transition(nodes[ib])) add(i, kNone, ib);
    }
  }
  return pairs;
}

bool accepted(const BabelPair& pair, const LengthLimits& limits) {
  return within(pair.a.length(), limits) && within(pair.length_b_with_transition(), limits);
}

BabelPairSet babel_pairs(const BabelFile& file, const SequenceLengthFn& seqlen) {
  BabelPairSet out;
  BabelPairStats& st = out.stats;
  for (const BabelSequence& seq : file.sequences) {
    ++st.sequences;
    if (!seq.frame_ann) continue;
    ++st.sequences_with_frame_labels;
    std::optional<int64_t> n = seqlen ? seqlen(seq) : std::nullopt;
    if (!n) {
      n = frames_at_30fps(seq.dur);
      ++st.sequences_length_from_dur;
    }
    if (*n < 0)
      throw Error("babel: sequence " + printable(seq.sid) + ": length " + std::to_string(*n) + " frames is negative");
    for (const BabelSegment& s : frame_segments(seq, *n))
      ++(is_pose_label(s.text) ? st.segments_dropped_pose : st.segments);
    for (BabelPair& p : sequence_pairs(seq, *n)) {
      ++st.pairs_found;
      st.pairs_from_transition += p.from_transition;
      st.pairs_eval += accepted(p, kEvalLimits);
      st.pairs_train += accepted(p, kTrainLimits);
      out.pairs.push_back(std::move(p));
    }
  }
  return out;
}

nlohmann::json stats_to_json(const BabelPairStats& s) {
  return {
      {"sequences", s.sequences},
      {"sequences_with_frame_labels", s.sequences_with_frame_labels},
      {"sequences_length_from_dur", s.sequences_length_from_dur},
      {"segments", s.segments},
      {"segments_dropped_pose", s.segments_dropped_pose},
      {"pairs_found", s.pairs_found},
      {"pairs_from_transition", s.pairs_from_transition},
      {"pairs_eval", s.pairs_eval},
      {"pairs_train", s.pairs_train},
  };
}

}  // namespace teach::data
