// teach prepare: a dataset file from a BVH corpus (labels table + rig maps) or from BABEL
// annotations over AMASS files, with the retargeting quality of every clip, rig and in total.
#include <cstdio>
#include <map>
#include <set>

#include "cli/commands.h"
#include "teach/body/retime.h"
#include "teach/core/error.h"
#include "teach/prepare/prepare.h"

namespace teach::cli {

void print_retarget_quality(const std::string& label, const prepare::RetargetQuality& q);

namespace {

struct Sum {
  int clips = 0, kept = 0;
  double bone = 0, bone_max = 0, torso = 0, root = 0, root_max = 0, foot = 0;
  int64_t frames = 0;
  void add(const prepare::ClipReport& r) {
    ++clips;
    kept += r.kept;
    if (r.frames == 0) return;
    const double w = double(r.frames);
    frames += r.frames;
    bone += w * r.quality.bone_mean_deg, torso += w * r.quality.torso_mean_deg;
    root += w * r.quality.root_error_m, foot += w * r.quality.foot_height_error_m;
    bone_max = std::max(bone_max, r.quality.bone_max_deg);
    root_max = std::max(root_max, r.quality.root_error_m);
  }
  void print(const std::string& label) const {
    const double n = frames ? double(frames) : 1.0;
    std::printf(
        "%-22s clips %3d kept %3d  bone mean %5.2f max %6.2f deg  torso %5.2f deg  root mean %5.3f max %5.3f m  "
        "foot-height %5.3f m\n",
        label.c_str(), clips, kept, bone / n, bone_max, torso / n, root / n, root_max, foot / n);
  }
};

}  // namespace

Command register_prepare(CLI::App& app) {
  auto* sub = app.add_subcommand("prepare", "Build a dataset file from a BVH corpus or from BABEL + AMASS");
  struct Opts {
    std::vector<std::string> labels;
    std::string rigs, babel_train, babel_val, amass, out, split = "clip", window_start = "any", segments, paraphrases;
    int64_t event_frames = 45;
    double stand_max_share = 0.15, min_share = 0.03;
    int val_percent = 15;
    std::vector<double> speeds;
    bool mirror = false, keep_tpose = false, quiet = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--bvh-labels", o->labels,
                  "labels.tsv of a BVH corpus (file, rig, text columns; paths relative to the table); repeatable");
  sub->add_option("--rigs", o->rigs, "Folder of rig maps <rig>.json (default: the rigs/ of teach's data folder)");
  sub->add_option("--babel-train", o->babel_train, "BABEL train json (with --amass)");
  sub->add_option("--babel-val", o->babel_val, "BABEL val json (with --amass)");
  sub->add_option("--amass", o->amass, "AMASS root folder (feat_p paths are relative to it)");
  sub->add_option("--val-percent", o->val_percent, "Share of clips in the validation split (BVH corpus)")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  sub->add_option("--split", o->split,
                  "BVH corpus: hold out whole clips (clip) or the last --val-percent of every clip (time)")
      ->check(CLI::IsMember({"clip", "time"}))
      ->capture_default_str();
  sub->add_option("--window-start", o->window_start,
                  "BVH corpus: training windows start anywhere (any) or at the left foot's strikes where one "
                  "fits the window lengths (left-foot-strike)")
      ->check(CLI::IsMember({"any", "left-foot-strike"}))
      ->capture_default_str();
  sub->add_flag("--keep-tpose", o->keep_tpose, "BVH corpus: keep a clip's leading T-pose frames");
  sub->add_flag("--mirror", o->mirror, "BVH corpus: also add every clip mirrored left/right (text: left <-> right)");
  sub->add_option("--speed", o->speeds,
                  "BVH corpus: also add every clip's training motion played at this speed (1.1: 10 % faster; "
                  "held-out parts stay at 1); repeatable")
      ->check(CLI::Range(body::kMinRetimeSpeed, body::kMaxRetimeSpeed));
  sub->add_option("--segments", o->segments,
                  "BVH corpus: frame-level labels (teach label's table): segments and pairs of consecutive "
                  "different actions for the clips it lists, pairs weighted by --stand-max-share / --min-share");
  sub->add_option("--event-frames", o->event_frames,
                  "With --segments: widen shorter turns, jumps, squats, raised arms, waves and kicks to this many "
                  "frames with their lead-in and settle")
      ->check(CLI::Range(15, 300))
      ->capture_default_str();
  sub->add_option("--stand-max-share", o->stand_max_share,
                  "With --segments: the most of the training draws whose second action is standing")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option(
         "--min-share", o->min_share,
         "With --segments: the least of the training draws of each primitive action (rare ones drawn more often)")
      ->check(CLI::Range(0.0, 0.2))
      ->capture_default_str();
  sub->add_option("--paraphrases", o->paraphrases,
                  "Paraphrase table (label, paraphrase, use): its training rows go into the dataset for the trainer's "
                  "text augmentation (paraphrase_share)");
  sub->add_option("--out", o->out, "Dataset file to write (.npz)")->required();
  sub->add_flag("--quiet", o->quiet, "Only the per-rig and total summary");
  return {
      sub, [o] {
        data::Dataset ds;
        if (!o->labels.empty()) {
          if (!o->amass.empty() || !o->babel_train.empty() || !o->babel_val.empty())
            throw Error("prepare: give either --bvh-labels or --babel-* with --amass, not both");
          prepare::BvhCorpusOptions opt;
          opt.labels.assign(o->labels.begin(), o->labels.end());
          opt.split = o->split == "time" ? prepare::SplitBy::time : prepare::SplitBy::clip;
          opt.mirror = o->mirror;
          opt.speeds = o->speeds;
          opt.window_start = o->window_start == "left-foot-strike" ? prepare::WindowStart::left_foot_strike
                                                                   : prepare::WindowStart::any;
          opt.trim_tpose = !o->keep_tpose;
          opt.rigs_dir = o->rigs.empty() ? data_dir() / "rigs" : std::filesystem::path(o->rigs);
          opt.val_percent = o->val_percent;
          opt.segments = o->segments;
          opt.event_frames = o->event_frames;
          opt.balance = {o->stand_max_share, o->min_share};
          opt.paraphrases = o->paraphrases;
          std::vector<prepare::ClipReport> report;
          ds = prepare::prepare_bvh_corpus(opt, report);
          std::map<std::string, Sum> per_rig;
          Sum total;
          for (const auto& r : report) {
            if (!o->quiet) {
              if (r.frames) print_retarget_quality(r.name, r.quality);
              if (!r.kept) std::printf("  skipped %s: %s\n", r.name.c_str(), r.reason.c_str());
              if (r.kept && r.tpose_frames)
                std::printf("  dropped the first %lld frames of %s (%.1f s): a T-pose\n", (long long)r.tpose_frames,
                            r.name.c_str(), double(r.tpose_frames) / opt.retarget.target_fps);
            }
            per_rig[r.rig].add(r);
            total.add(r);
          }
          std::printf("\nper rig (means weighted by frames; bone = articulated bones, torso = rigid torso bones)\n");
          for (const auto& [rig, s] : per_rig) s.print(rig);
          total.print("total");
          ds.meta["source"] = "bvh-corpus";
        } else {
          if (o->amass.empty() || (o->babel_train.empty() && o->babel_val.empty()))
            throw Error("prepare: give --bvh-labels FILE, or --babel-train/--babel-val with --amass DIR");
          prepare::BabelAmassOptions opt{o->babel_train, o->babel_val, o->amass};
          prepare::BabelReport rep;
          ds = prepare::prepare_babel_amass(opt, rep);
          std::printf("sequences %lld, with frame labels %lld, AMASS file missing %lld, clips %lld, pairs %lld\n",
                      (long long)rep.sequences, (long long)rep.with_frame_labels, (long long)rep.missing_amass,
                      (long long)rep.clips, (long long)rep.pairs);
          ds.meta["source"] = "babel-amass";
        }
        int64_t val_clips = 0, val_pairs = 0;
        for (const auto& c : ds.clips) val_clips += c.val;
        for (const auto& p : ds.pairs) val_pairs += ds.clips[p.clip].val;
        // Texts that have clips but no training pair cannot be learned: name them. (And count
        // the texts the validation split tests.)
        std::map<std::string, int64_t> train_pairs;
        std::set<std::string> tested;
        // Labelled clips (--segments) carry their labels' texts in the segments, others their own.
        for (const auto& g : ds.segments)
          if (!g.text.empty()) train_pairs.emplace(g.text, 0);
        for (const auto& p : ds.pairs)
          if (!ds.clips[p.clip].val)
            ++train_pairs[p.text_b];
          else
            tested.insert(p.text_b);
        std::vector<std::string> without;
        for (const auto& [text, n] : train_pairs)
          if (n == 0) without.push_back(text);
        if (!train_pairs.empty() && ds.meta["source"] == "bvh-corpus") {
          std::printf("texts %zu, with held-out pairs %zu, with training pairs %zu", train_pairs.size(), tested.size(),
                      train_pairs.size() - without.size());
          for (size_t i = 0; i < without.size(); ++i)
            std::printf("%s'%s'", i ? ", " : "; without: ", without[i].c_str());
          std::printf("\n");
        }
        if (ds.meta.contains("balance")) {
          int64_t windows = 0, changes = 0;
          for (const auto& p : ds.pairs)
            if (!ds.clips[p.clip].val) (p.source == data::PairSource::window ? windows : changes) += 1;
          std::printf("training pairs: %lld windows of one action, %lld of two consecutive different actions\n",
                      (long long)windows, (long long)changes);
          std::printf("draws by the second action's primitive (share, pairs):");
          for (const auto& [g, v] : ds.meta["balance"]["by_second_action"].items())
            std::printf(" %s %.1f %% (%lld);", g.c_str(), 100.0 * v["share"].get<double>(),
                        (long long)v["pairs"].get<int64_t>());
          std::printf("\n");
        }
        data::save_dataset(o->out, ds);
        std::printf("wrote %s: %zu clips (%lld val), %lld frames, %zu segments, %zu pairs (%lld val)\n", o->out.c_str(),
                    ds.clips.size(), (long long)val_clips, (long long)ds.total_frames(), ds.segments.size(),
                    ds.pairs.size(), (long long)val_pairs);
        return 0;
      }};
}

}  // namespace teach::cli
