#include "teach/prepare/prepare.h"

#include <map>
#include <random>
#include <sstream>

#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/core/progress.h"
#include "teach/data/amass.h"
#include "teach/data/babel.h"
#include "teach/data/bvh.h"
#include "teach/data/dataset_motion.h"
#include "teach/features/normalization.h"
#include "teach/geometry/rotation.h"

namespace teach::prepare {
namespace {

using Row = std::map<std::string, std::string>;

std::vector<Row> read_tsv(const std::filesystem::path& path) {
  std::istringstream in(read_input(path, InputKind::label_table));
  std::vector<std::string> header;
  std::vector<Row> rows;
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
      for (const char* need : {"file", "rig", "text"})
        if (std::find(header.begin(), header.end(), need) == header.end())
          throw Error("labels: " + path.string() + ": the header has no '" + need + "' column");
      continue;
    }
    if (cols.size() > header.size())
      throw Error("labels: " + path.string() + ":" + std::to_string(lineno) + ": more columns than the header");
    Row r;
    for (size_t i = 0; i < cols.size(); ++i) r[header[i]] = cols[i];
    if (r["file"].empty())
      throw Error("labels: " + path.string() + ":" + std::to_string(lineno) + ": empty file column");
    rows.push_back(std::move(r));
  }
  if (header.empty()) throw Error("labels: " + path.string() + ": empty file");
  return rows;
}

// Appends a clip's motion to the dataset's arrays (float32 rot6d and translation).
void append_motion(data::Dataset& ds, const body::Motion& m) {
  for (const auto& R : m.rots)
    for (int k = 0; k < 6; ++k) ds.rot6d.push_back(float(R.m[k]));
  for (const auto& t : m.trans) ds.trans.insert(ds.trans.end(), {float(t.x), float(t.y), float(t.z)});
}

std::string clip_name_of(const std::string& file) {
  std::string n = file;
  if (n.rfind("bvh/", 0) == 0) n = n.substr(4);
  if (n.size() > 4 && n.substr(n.size() - 4) == ".bvh") n.resize(n.size() - 4);
  return n;
}

}  // namespace

data::Dataset prepare_bvh_corpus(const BvhCorpusOptions& opt, std::vector<ClipReport>& report) {
  const auto rows = read_tsv(opt.labels);
  const auto root = opt.labels.parent_path();
  std::map<std::string, body::RigMap> maps;
  data::Dataset ds;
  Progress bar("prepare", int64_t(rows.size()));
  int64_t done = 0;
  for (const auto& row : rows) {
    ClipReport rep;
    rep.name = clip_name_of(row.at("file"));
    rep.rig = row.at("rig");
    bar.update(done++, rep.name);
    if (!maps.count(rep.rig)) {
      const auto p = opt.rigs_dir / (rep.rig + ".json");
      if (!std::filesystem::exists(p))
        throw Error("prepare: no rig map for rig '" + rep.rig + "' (expected " + p.string() + ")");
      maps[rep.rig] = body::load_rig_map(p);
    }
    // A file that cannot be read at all (missing, not a regular file, over the limit, not text)
    // stops the run: the corpus is broken. One that reads but does not parse or retarget well
    // is dropped with its reason.
    const auto file = root / row.at("file");
    const std::string text = read_input(file, InputKind::bvh);
    try {
      const auto bvh = data::parse_bvh(text, file.string());
      auto r = body::retarget_bvh(bvh, maps[rep.rig], opt.retarget);
      rep.frames = r.motion.frames();
      rep.quality = r.quality;
      if (r.quality.bone_mean_deg >= opt.max_bone_deg)
        rep.reason = "bone-direction error over the limit";
      else if (r.quality.root_error_m >= opt.max_root_m)
        rep.reason = "root error over the limit";
      if (!rep.reason.empty()) {
        report.push_back(rep);
        continue;
      }
      rep.kept = true;
      const int32_t clip = int32_t(ds.clips.size());
      ds.clips.push_back({rep.name, row.count("text") ? row.at("text") : "", rep.rig, ds.total_frames(), rep.frames,
                          data::split_is_val(rep.name, opt.val_percent)});
      append_motion(ds, r.motion);
      ds.segments.push_back({clip, 0, rep.frames, ds.clips.back().text});
      // Consecutive windows of seeded random length; the last window takes the remainder when
      // it is long enough.
      std::mt19937_64 rng(data::fnv1a64(rep.name.data(), rep.name.size()));
      std::uniform_int_distribution<int> len(opt.window_min, opt.window_max);
      std::vector<int64_t> cuts = {0};
      while (true) {
        const int64_t next = cuts.back() + len(rng);
        if (next > rep.frames) break;
        cuts.push_back(next);
      }
      if (rep.frames - cuts.back() >= opt.window_min) cuts.push_back(rep.frames);
      const auto& text = ds.clips.back().text;
      for (size_t k = 0; k + 2 < cuts.size(); ++k)
        ds.pairs.push_back({clip, cuts[k], cuts[k + 1], cuts[k + 1], cuts[k + 2], text, text, false});
    } catch (const Error& e) {
      rep.reason = e.what();
    }
    report.push_back(rep);
  }
  bar.finish();
  if (ds.clips.empty()) throw Error("prepare: no clip of " + opt.labels.string() + " could be used");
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
  std::vector<std::vector<double>> feats;
  for (const auto& p : ds.pairs)
    if (!ds.clips[p.clip].val) feats.push_back(data::pair_features(ds, p));
  if (feats.empty())
    for (const auto& p : ds.pairs) feats.push_back(data::pair_features(ds, p));  // val-only data: stats from it
  if (feats.empty()) throw Error("prepare: no pairs to compute statistics from");
  const auto norm = features::Normalizer::compute(feats);
  ds.mean = norm.mean();
  ds.std = norm.std();
}

}  // namespace teach::prepare
