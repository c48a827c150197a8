#include "teach/eval/evaluator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "teach/body/fk.h"
#include "teach/core/error.h"
#include "teach/core/progress.h"
#include "teach/data/dataset_motion.h"
#include "teach/eval/faithfulness.h"
#include "teach/runtime/runtime.h"

namespace teach::eval {
namespace {

struct Setting {
  int64_t window;
  Align align;
  bool main;
};

// The settings a model is evaluated in (see the header).
std::vector<Setting> settings_for(Method method, const EvalOptions& opt) {
  if (method == Method::joint) return {{0, Align::none, true}};
  std::vector<Setting> s = {{opt.slerp_window, opt.align, true}};
  for (auto a : {Align::full, Align::none})
    if (!(opt.slerp_window == 0 && opt.align == a)) s.push_back({0, a, false});
  return s;
}

std::string fmt(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string ape_ave_cells(const ApeAve& m) {
  std::string s;
  for (double v :
       {m.ape_root, m.ape_traj, m.ape_local, m.ape_global, m.ave_root, m.ave_traj, m.ave_local, m.ave_global})
    s += " " + fmt(v) + " |";
  return s;
}

std::string run_name(const RunResult& r) {
  std::string s = r.label;
  if (r.method != r.label)
    s += " (" + r.method + (r.method == "teach" ? ", P = " + std::to_string(r.hist_frames) : "") + ")";
  return s;
}

// Runs fn(0 .. n-1) on `workers` threads (the caller's included); each generation then runs on
// one thread, since pairs are the better grain for small models. The first exception
// stops the rest and is rethrown.
void parallel_for(int64_t n, int workers, const std::function<void(int64_t)>& fn, const std::function<void()>& tick) {
  std::atomic<int64_t> next{0};
  std::exception_ptr failure;
  std::mutex mu;
  auto work = [&] {
    for (int64_t i; (i = next++) < n;) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!failure) failure = std::current_exception();
        next = n;
      }
      std::lock_guard<std::mutex> lock(mu);
      tick();
    }
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
}

// The texts with the most training pairs (each pair counts for both of its texts).
std::vector<std::string> most_frequent_texts(const data::Dataset& ds, int64_t n) {
  std::map<std::string, int64_t> count;
  for (const auto& p : ds.pairs)
    if (!ds.clips.at(p.clip).val) ++count[p.text_a], ++count[p.text_b];
  std::vector<std::pair<std::string, int64_t>> v(count.begin(), count.end());
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<std::string> out;
  for (const auto& [t, c] : v)
    if (static_cast<int64_t>(out.size()) < n && !t.empty()) out.push_back(t);
  return out;
}

}  // namespace

std::vector<data::DatasetPair> eval_pairs(const data::Dataset& ds, const std::string& split, int64_t min_frames) {
  if (split != "val" && split != "train" && split != "all")
    throw Error("--split must be val, train or all, not '" + split + "'");
  std::vector<data::DatasetPair> out;
  for (const auto& p : ds.pairs) {
    const bool val = ds.clips.at(p.clip).val;
    if ((split == "val" && !val) || (split == "train" && val)) continue;
    if (p.t_begin - p.a_begin < min_frames || p.b_end - p.t_begin < min_frames) continue;
    out.push_back(p);
  }
  return out;
}

JointSeq clip_joints(const data::Dataset& ds, int32_t clip, int64_t begin, int64_t end) {
  const auto m = data::clip_motion(ds, clip, begin, end);
  const auto j = body::forward_kinematics(m.rots, m.trans);
  return from_zup(&j[0].x, m.frames());
}

JointSeq result_joints(const io::MotionResult& m) { return from_zup(m.joints.data(), m.frames); }

EvalReport evaluate(const data::Dataset& ds, const std::string& dataset_name, const std::vector<EvalModel>& models,
                    std::shared_ptr<text::TextEncoder> text, const EvalOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (models.empty()) throw Error("no model to evaluate (give --model LABEL=FILE)");
  if (opt.samples < 1) throw Error("--samples must be at least 1, got " + std::to_string(opt.samples));
  if (opt.slerp_window < 0) throw Error("--slerp-window must be >= 0, got " + std::to_string(opt.slerp_window));
  std::set<std::string> labels;
  for (const auto& m : models)
    if (!labels.insert(m.label).second) throw Error("model label '" + m.label + "' given twice");

  std::vector<std::unique_ptr<generate::Generator>> gens;
  int64_t min_frames = opt.slerp_window + 1;
  for (const auto& m : models) {
    gens.push_back(std::make_unique<generate::Generator>(m.path, text));
    const auto& cfg = gens.back()->model_config();
    if (cfg.is_teach()) min_frames = std::max(min_frames, cfg.hist_frames + 1);
  }
  auto pairs = eval_pairs(ds, opt.split, min_frames);
  if (opt.max_pairs > 0 && static_cast<int64_t>(pairs.size()) > opt.max_pairs) pairs.resize(opt.max_pairs);
  if (pairs.empty())
    throw Error("dataset " + dataset_name + " has no " + opt.split + " pairs with both actions longer than " +
                std::to_string(min_frames - 1) + " frames");
  const int64_t P = static_cast<int64_t>(pairs.size()), S = opt.samples;

  // Every text once, up front: the workers then only read the cache.
  std::set<std::string> texts;
  for (const auto& p : pairs) {
    texts.insert(p.text_a), texts.insert(p.text_b);
    texts.insert(p.text_a + ", " + p.text_b);  // the Joint model's input
  }
  const auto faith_texts =
      opt.faith_labels > 0 ? most_frequent_texts(ds, opt.faith_labels) : std::vector<std::string>{};
  texts.insert(faith_texts.begin(), faith_texts.end());
  for (const auto& t : texts) text->encode(t, default_threads());
  const int64_t FS = opt.faith_samples, FT = static_cast<int64_t>(faith_texts.size());

  std::vector<JointSeq> gt(P);
  for (int64_t k = 0; k < P; ++k) gt[k] = clip_joints(ds, pairs[k].clip, pairs[k].a_begin, pairs[k].b_end);

  struct Job {
    size_t model;
    Setting setting;
  };
  std::vector<Job> jobs;
  for (size_t i = 0; i < models.size(); ++i)
    for (const auto& s : settings_for(gens[i]->method(), opt)) jobs.push_back({i, s});

  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int workers = static_cast<int>(std::min<int64_t>(opt.jobs > 0 ? opt.jobs : hw, P * S));
  Progress progress("eval", static_cast<int64_t>(jobs.size()) * P * S + static_cast<int64_t>(models.size()) * FT * FS);
  int64_t done = 0;

  EvalReport rep;
  rep.dataset = dataset_name;
  rep.split = opt.split;
  rep.pairs = P;
  rep.samples = S;
  for (const auto& job : jobs) {
    std::vector<JointSeq> out(P * S);
    parallel_for(
        P * S, workers,
        [&](int64_t i) {
          const auto& p = pairs[i / S];
          generate::GenerateOptions g;
          g.slerp_window = job.setting.window;
          g.align = job.setting.align;
          g.seed = static_cast<uint64_t>(i);  // pair k, sample s: k * S + s
          g.threads = workers > 1 ? 1 : default_threads();
          const std::vector<generate::Action> actions = {{p.text_a, p.t_begin - p.a_begin},
                                                         {p.text_b, p.b_end - p.t_begin}};
          out[i] = result_joints(gens[job.model]->generate(actions, g));
        },
        [&] { progress.update(++done, models[job.model].label); });

    RunResult r;
    r.label = models[job.model].label;
    r.method = std::string(to_string(gens[job.model]->method()));
    r.hist_frames = gens[job.model]->model_config().hist_frames;
    r.slerp_window = job.setting.window;
    r.align = r.method == "joint" ? "n/a" : std::string(to_string(job.setting.align));
    r.main = job.setting.main;
    ApeAveAccumulator acc;
    JerkAccumulator jerk;
    PlausibilityAccumulator plaus;
    double trans = 0;
    for (int64_t i = 0; i < P * S; ++i) {
      const auto& p = pairs[i / S];
      const int64_t len0 = p.t_begin - p.a_begin;
      acc.add(out[i], gt[i / S]);
      plaus.add(out[i]);
      trans += transition_distance(out[i], len0);
      const int64_t T = std::min(out[i].frames, gt[i / S].frames);
      JointSeq g, t;
      g.frames = t.frames = T;
      g.xyz = canonicalize(out[i].head(T)).global;
      t.xyz = canonicalize(gt[i / S].head(T)).global;
      jerk.add(g, t, {len0});
    }
    r.sequences = acc.sequences();
    r.frames = acc.frames();
    r.ape_ave = acc.result();
    r.transition = trans / static_cast<double>(P * S);
    r.plausibility = plaus.result();
    r.jerk_windows = jerk.windows();
    if (jerk.windows() > 0) {
      r.peak_jerk = jerk.peak_jerk();
      r.auj = jerk.auj();
      rep.gt_peak_jerk = jerk.peak_jerk(false);
    }
    rep.runs.push_back(r);
  }

  // Text faithfulness: real reference windows from the segments with those texts, every clip
  // and held-out clips only; then each model's single-action samples are classified.
  if (FT > 0) {
    const std::set<std::string> wanted(faith_texts.begin(), faith_texts.end());
    NearestNeighbour all, heldout, train_only;
    std::vector<std::pair<std::vector<double>, std::string>> heldout_windows;
    for (const auto& seg : ds.segments) {
      if (!wanted.count(seg.text)) continue;
      const bool val = ds.clips.at(seg.clip).val;
      for (auto [b, e] : windows_in(seg.begin, seg.end, opt.faith_frames, opt.faith_frames / 2, opt.faith_frames / 2)) {
        auto f = pose_features(clip_joints(ds, seg.clip, b, e), ds.fps);
        all.add(f, seg.text);
        if (val) {
          heldout.add(f, seg.text);
          heldout_windows.emplace_back(f, seg.text);
        } else {
          train_only.add(std::move(f), seg.text);
        }
      }
    }
    all.fit();
    const auto heldout_texts = heldout.labels();
    if (heldout.size() > 0) heldout.fit();
    for (const auto& t : faith_texts)
      if (heldout_texts.count(t)) rep.faith_heldout_texts.push_back(t);
    // The classifier's ceiling on real motion: held-out windows against the training clips' windows.
    if (train_only.size() > 0) {
      train_only.fit();
      for (const auto& [f, t] : heldout_windows) {
        ++rep.real_heldout_windows;
        rep.real_heldout_correct += train_only.classify(f) == t;
      }
    }
    rep.faith_texts = faith_texts;
    rep.faith_samples = FS;
    rep.faith_frames = opt.faith_frames;
    for (size_t m = 0; m < models.size(); ++m) {
      std::vector<std::vector<double>> feats(FT * FS);
      parallel_for(
          FT * FS, workers,
          [&](int64_t i) {
            generate::GenerateOptions g;
            g.seed = 1000000 + static_cast<uint64_t>(i);  // text k, sample s: k * FS + s
            g.threads = workers > 1 ? 1 : default_threads();
            const auto motion = gens[m]->generate({{faith_texts[i / FS], opt.faith_frames}}, g);
            feats[i] = pose_features(result_joints(motion), motion.fps);
          },
          [&] { progress.update(++done, models[m].label + " faithfulness"); });
      FaithfulnessResult f;
      f.label = models[m].label;
      f.method = std::string(to_string(gens[m]->method()));
      for (int64_t k = 0; k < FT; ++k) {
        int64_t correct = 0;
        for (int64_t s = 0; s < FS; ++s) {
          const auto& q = feats[k * FS + s];
          correct += all.classify(q) == faith_texts[k];
          if (heldout_texts.count(faith_texts[k])) {
            ++f.heldout_samples;
            f.correct_heldout += heldout.classify(q) == faith_texts[k];
          }
        }
        f.samples += FS;
        f.correct_all += correct;
        f.correct_per_text.emplace_back(faith_texts[k], correct);
      }
      rep.faithfulness.push_back(f);
    }
  }

  progress.finish();
  PlausibilityAccumulator gt_plaus;
  for (const auto& g : gt) gt_plaus.add(g);
  rep.gt_plausibility = gt_plaus.result();
  for (int64_t k = 0; k < P; ++k) rep.gt_transition += transition_distance(gt[k], pairs[k].t_begin - pairs[k].a_begin);
  rep.gt_transition /= static_cast<double>(P);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

namespace {
nlohmann::json plausibility_json(const Plausibility& p) {
  return {{"foot_skating_mps", p.skating},
          {"foot_contact_fraction", p.contact_fraction},
          {"penetration_mean_m", p.penetration},
          {"penetration_max_m", p.penetration_max},
          {"mean_jerk", p.mean_jerk},
          {"root_speed_mps", p.root_speed}};
}

std::string pct(int64_t a, int64_t b) { return b ? fmt(100.0 * double(a) / double(b), 1) + " %" : "n/a"; }
}  // namespace

nlohmann::json EvalReport::to_json() const {
  nlohmann::json runs_j = nlohmann::json::array();
  for (const auto& r : runs) {
    const auto& m = r.ape_ave;
    runs_j.push_back(
        {{"label", r.label},
         {"method", r.method},
         {"hist_frames", r.hist_frames},
         {"slerp_window", r.slerp_window},
         {"align", r.align},
         {"main", r.main},
         {"sequences", r.sequences},
         {"frames", r.frames},
         {"APE",
          {{"root", m.ape_root}, {"traj", m.ape_traj}, {"mean_local", m.ape_local}, {"mean_global", m.ape_global}}},
         {"AVE",
          {{"root", m.ave_root}, {"traj", m.ave_traj}, {"mean_local", m.ave_local}, {"mean_global", m.ave_global}}},
         {"transition_distance", r.transition},
         {"peak_jerk", r.peak_jerk},
         {"auj", r.auj},
         {"jerk_windows", r.jerk_windows},
         {"plausibility", plausibility_json(r.plausibility)}});
  }
  nlohmann::json faith = nlohmann::json::array();
  for (const auto& f : faithfulness) {
    nlohmann::json per = nlohmann::json::object();
    for (const auto& [t, c] : f.correct_per_text) per[t] = c;
    faith.push_back({{"label", f.label},
                     {"method", f.method},
                     {"samples", f.samples},
                     {"top1_all", f.samples ? double(f.correct_all) / double(f.samples) : 0.0},
                     {"heldout_samples", f.heldout_samples},
                     {"top1_heldout", f.heldout_samples ? double(f.correct_heldout) / double(f.heldout_samples) : 0.0},
                     {"correct_per_text", per}});
  }
  return {
      {"dataset", dataset},
      {"split", split},
      {"pairs", pairs},
      {"samples", samples},
      {"units", {{"APE", "m"}, {"AVE", "m^2"}, {"transition_distance", "m"}, {"jerk", "m / frame^3 (30 fps)"}}},
      {"ground_truth", {{"transition_distance", gt_transition}, {"peak_jerk", gt_peak_jerk}}},
      {"runs", runs_j},
      {"ground_truth_plausibility", plausibility_json(gt_plausibility)},
      {"faithfulness",
       {{"texts", faith_texts},
        {"heldout_texts", faith_heldout_texts},
        {"samples_per_text", faith_samples},
        {"frames", faith_frames},
        {"real_heldout_windows", real_heldout_windows},
        {"real_heldout_top1", real_heldout_windows ? double(real_heldout_correct) / double(real_heldout_windows) : 0.0},
        {"models", faith}}},
      {"seconds", seconds}};
}

std::string EvalReport::markdown() const {
  std::ostringstream o;
  const char* cols =
      " APE root | APE global traj | APE mean local | APE mean global | AVE root | AVE global traj | AVE mean local | "
      "AVE mean global |";
  const char* rule = "---|---|---|---|---|---|---|---|";
  o << "Evaluation on " << dataset << ", split " << split << ": " << pairs << " pairs x " << samples
    << " sample(s)\n\n";

  o << "Table 1 (methods; main setting)\n\n| Method |" << cols << "\n|---|" << rule << "\n";
  for (const auto& r : runs)
    if (r.main) {
      std::string setting = r.method == "joint" ? "" : r.slerp_window > 0 ? "" : " (no Slerp)";
      o << "| " << run_name(r) << setting << " |" << ape_ave_cells(r.ape_ave) << "\n";
    }

  // Table 2: per TEACH/Independent model, the no-Slerp runs with and without alignment.
  o << "\nTable 2 (Slerp and alignment; transition distance in m)\n\n| Method | Transition w/ align. | Transition "
       "w/out align. |"
    << cols << "\n|---|---|---|" << rule << "\n";
  std::map<std::string, std::vector<const RunResult*>> by_label;
  std::vector<std::string> order;
  for (const auto& r : runs) {
    if (!by_label.count(r.label)) order.push_back(r.label);
    by_label[r.label].push_back(&r);
  }
  auto find = [&](const std::string& label, int64_t window, const std::string& align) -> const RunResult* {
    for (auto* r : by_label[label])
      if (r->slerp_window == window && r->align == align) return r;
    return nullptr;
  };
  for (const auto& label : order) {
    const RunResult* first = by_label[label].front();
    if (first->method == "joint") continue;
    const auto* with = find(label, 0, "full");
    const auto* without = find(label, 0, "none");
    if (with)
      o << "| " << run_name(*with) << " (no Slerp) | " << fmt(with->transition) << " | "
        << (without ? fmt(without->transition) : "n/a") << " |" << ape_ave_cells(with->ape_ave) << "\n";
  }
  for (const auto& label : order)
    for (auto* r : by_label[label])
      if (r->main && r->method != "joint" && r->slerp_window > 0)
        o << "| " << run_name(*r) << " | n/a | n/a |" << ape_ave_cells(r->ape_ave) << "\n";
  for (const auto& r : runs)
    if (r.method == "joint")
      o << "| " << run_name(r) << " (one pass, not in the paper) | n/a | " << fmt(r.transition) << " |"
        << ape_ave_cells(r.ape_ave) << "\n";
  o << "| ground truth (real pairs) | n/a | " << fmt(gt_transition) << " |";
  for (int i = 0; i < 8; ++i) o << " |";
  o << "\n";

  // Table 3: TEACH models by P.
  std::vector<const RunResult*> teach_main;
  std::set<int64_t> ps;
  for (const auto& r : runs)
    if (r.main && r.method == "teach") teach_main.push_back(&r), ps.insert(r.hist_frames);
  if (ps.size() > 1) {
    std::sort(teach_main.begin(), teach_main.end(), [](auto* a, auto* b) { return a->hist_frames < b->hist_frames; });
    o << "\nTable 3 (number of past frames P; TEACH, main setting)\n\n| P |" << cols << "\n|---|" << rule << "\n";
    for (auto* r : teach_main)
      o << "| " << r->hist_frames << " (" << r->label << ") |" << ape_ave_cells(r->ape_ave) << "\n";
  }

  o << "\nJerk around the transition (30-frame window; m / frame^3 at 30 fps; ground-truth Peak Jerk "
    << fmt(gt_peak_jerk, 4) << ")\n\n| Run | Slerp W | Alignment | Peak Jerk | AUJ |\n|---|---|---|---|---|\n";
  for (const auto& r : runs)
    o << "| " << run_name(r) << " | " << r.slerp_window << " | " << r.align << " | " << fmt(r.peak_jerk, 4) << " | "
      << fmt(r.auj, 4) << " |\n";

  o << "\nPhysical plausibility (feet within 5 cm of the floor count as in contact; floor at height 0)\n\n"
       "| Motion | Foot skating (m/s) | Foot contact | Penetration mean (cm) | Penetration max (cm) | Mean jerk (m / "
       "frame^3) | Root speed (m/s) |\n"
       "|---|---|---|---|---|---|---|\n";
  auto plaus_row = [&](const std::string& name, const Plausibility& p) {
    o << "| " << name << " | " << fmt(p.skating) << " | " << fmt(100 * p.contact_fraction, 1) << " % | "
      << fmt(100 * p.penetration, 2) << " | " << fmt(100 * p.penetration_max, 2) << " | " << fmt(p.mean_jerk, 4)
      << " | " << fmt(p.root_speed) << " |\n";
  };
  plaus_row("ground truth (real pairs)", gt_plausibility);
  for (const auto& r : runs)
    if (r.main) plaus_row(run_name(r), r.plausibility);

  if (!faithfulness.empty()) {
    const size_t K = faith_heldout_texts.size();
    o << "\nText faithfulness (top-1 nearest real window in pose-feature space; " << faith_texts.size()
      << " most frequent training texts x " << faith_samples << " samples of " << faith_frames << " frames)\n\n"
      << "| Model | vs windows of every clip (" << faith_texts.size() << " texts, chance "
      << fmt(100.0 / double(faith_texts.size()), 1) << " %) | vs held-out windows only (" << K
      << " texts with held-out clips, chance " << (K ? fmt(100.0 / double(K), 1) + " %" : "n/a")
      << ") |\n|---|---|---|\n";
    for (const auto& f : faithfulness)
      o << "| " << f.label << " | " << pct(f.correct_all, f.samples) << " (" << f.correct_all << "/" << f.samples
        << ") | " << pct(f.correct_heldout, f.heldout_samples) << " (" << f.correct_heldout << "/" << f.heldout_samples
        << ") |\n";
    o << "| real held-out windows vs training clips' windows (classifier ceiling) | | "
      << pct(real_heldout_correct, real_heldout_windows) << " (" << real_heldout_correct << "/" << real_heldout_windows
      << ") |\n";
  }
  return o.str();
}

}  // namespace teach::eval
