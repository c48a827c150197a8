#include "teach/eval/evaluator.h"

#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "teach/body/fk.h"
#include "teach/core/error.h"
#include "teach/core/progress.h"
#include "teach/prepare/prepare.h"

namespace teach::eval {
namespace {

const char* align_name(generate::Align a) {
  switch (a) {
    case generate::Align::full: return "full";
    case generate::Align::translation: return "translation";
    case generate::Align::none: return "none";
  }
  return "?";
}

const char* method_name(generate::Method m) {
  switch (m) {
    case generate::Method::teach: return "teach";
    case generate::Method::independent: return "independent";
    case generate::Method::joint: return "joint";
  }
  return "?";
}

struct Setting {
  int64_t window;
  generate::Align align;
  bool main;
};

// The settings a model is evaluated in (see the header).
std::vector<Setting> settings_for(generate::Method method, const EvalOptions& opt) {
  if (method == generate::Method::joint) return {{0, generate::Align::none, true}};
  std::vector<Setting> s = {{opt.slerp_window, opt.align, true}};
  for (auto a : {generate::Align::full, generate::Align::none})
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
  for (double v : {m.ape_root, m.ape_traj, m.ape_local, m.ape_global, m.ave_root, m.ave_traj, m.ave_local, m.ave_global})
    s += " " + fmt(v) + " |";
  return s;
}

std::string run_name(const RunResult& r) {
  std::string s = r.label;
  if (r.method != r.label) s += " (" + r.method + (r.method == "teach" ? ", P = " + std::to_string(r.hist_frames) : "") + ")";
  return s;
}

}  // namespace

std::vector<data::DatasetPair> eval_pairs(const data::Dataset& ds, const std::string& split, int64_t min_frames) {
  if (split != "val" && split != "train" && split != "all") throw Error("--split must be val, train or all, not '" + split + "'");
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
  auto m = prepare::clip_motion(ds, clip, begin, end);
  auto j = body::forward_kinematics(m.rots.to(torch::kFloat64), m.trans.to(torch::kFloat64)).contiguous();
  return from_zup(j.data_ptr<double>(), j.size(0));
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
  if (pairs.empty()) throw Error("dataset " + dataset_name + " has no " + opt.split + " pairs with both actions longer than " +
                                 std::to_string(min_frames - 1) + " frames");
  const int64_t P = static_cast<int64_t>(pairs.size()), S = opt.samples;

  // Every text once, up front: the workers then only read the cache.
  std::set<std::string> texts;
  for (const auto& p : pairs) {
    texts.insert(p.text_a), texts.insert(p.text_b);
    texts.insert(p.text_a + ", " + p.text_b);  // the Joint model's input
  }
  for (const auto& t : texts) text->encode({t});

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
  Progress progress("eval", static_cast<int64_t>(jobs.size()) * P * S);
  std::mutex progress_mu;
  int64_t done = 0;

  EvalReport rep;
  rep.dataset = dataset_name;
  rep.split = opt.split;
  rep.pairs = P;
  rep.samples = S;
  for (const auto& job : jobs) {
    std::vector<JointSeq> out(P * S);
    std::atomic<int64_t> next{0};
    std::exception_ptr failure;
    std::mutex failure_mu;
    auto work = [&] {
      if (workers > 1) at::set_num_threads(1);  // parallel over pairs instead of inside ops
      for (int64_t i; (i = next++) < P * S;) {
        try {
          const auto& p = pairs[i / S];
          generate::GenerateOptions g;
          g.slerp_window = job.setting.window;
          g.align = job.setting.align;
          g.seed = static_cast<uint64_t>(i);  // pair k, sample s: k * S + s
          const std::vector<generate::Action> actions = {{p.text_a, p.t_begin - p.a_begin}, {p.text_b, p.b_end - p.t_begin}};
          out[i] = result_joints(gens[job.model]->generate(actions, g));
        } catch (...) {
          std::lock_guard<std::mutex> lock(failure_mu);
          if (!failure) failure = std::current_exception();
          next = P * S;
        }
        std::lock_guard<std::mutex> lock(progress_mu);
        progress.update(++done, models[job.model].label);
      }
    };
    std::vector<std::thread> threads;
    for (int w = 1; w < workers; ++w) threads.emplace_back(work);
    {
      // The calling thread works too, with its own thread count restored afterwards.
      const int before = at::get_num_threads();
      work();
      if (workers > 1) at::set_num_threads(before);
    }
    for (auto& t : threads) t.join();
    if (failure) std::rethrow_exception(failure);

    RunResult r;
    r.label = models[job.model].label;
    r.method = method_name(gens[job.model]->method());
    r.hist_frames = gens[job.model]->model_config().hist_frames;
    r.slerp_window = job.setting.window;
    r.align = r.method == "joint" ? "n/a" : align_name(job.setting.align);
    r.main = job.setting.main;
    ApeAveAccumulator acc;
    JerkAccumulator jerk;
    double trans = 0;
    for (int64_t i = 0; i < P * S; ++i) {
      const auto& p = pairs[i / S];
      const int64_t len0 = p.t_begin - p.a_begin;
      acc.add(out[i], gt[i / S]);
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
    r.jerk_windows = jerk.windows();
    if (jerk.windows() > 0) {
      r.peak_jerk = jerk.peak_jerk();
      r.auj = jerk.auj();
      rep.gt_peak_jerk = jerk.peak_jerk(false);
    }
    rep.runs.push_back(r);
  }
  progress.finish();
  for (int64_t k = 0; k < P; ++k) rep.gt_transition += transition_distance(gt[k], pairs[k].t_begin - pairs[k].a_begin);
  rep.gt_transition /= static_cast<double>(P);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

nlohmann::json EvalReport::to_json() const {
  nlohmann::json runs_j = nlohmann::json::array();
  for (const auto& r : runs) {
    const auto& m = r.ape_ave;
    runs_j.push_back({{"label", r.label},
                      {"method", r.method},
                      {"hist_frames", r.hist_frames},
                      {"slerp_window", r.slerp_window},
                      {"align", r.align},
                      {"main", r.main},
                      {"sequences", r.sequences},
                      {"frames", r.frames},
                      {"APE", {{"root", m.ape_root}, {"traj", m.ape_traj}, {"mean_local", m.ape_local}, {"mean_global", m.ape_global}}},
                      {"AVE", {{"root", m.ave_root}, {"traj", m.ave_traj}, {"mean_local", m.ave_local}, {"mean_global", m.ave_global}}},
                      {"transition_distance", r.transition},
                      {"peak_jerk", r.peak_jerk},
                      {"auj", r.auj},
                      {"jerk_windows", r.jerk_windows}});
  }
  return {{"dataset", dataset},
          {"split", split},
          {"pairs", pairs},
          {"samples", samples},
          {"units", {{"APE", "m"}, {"AVE", "m^2"}, {"transition_distance", "m"}, {"jerk", "m / frame^3 (30 fps)"}}},
          {"ground_truth", {{"transition_distance", gt_transition}, {"peak_jerk", gt_peak_jerk}}},
          {"runs", runs_j},
          {"seconds", seconds}};
}

std::string EvalReport::markdown() const {
  std::ostringstream o;
  const char* cols = " APE root | APE global traj | APE mean local | APE mean global | AVE root | AVE global traj | AVE mean local | AVE mean global |";
  const char* rule = "---|---|---|---|---|---|---|---|";
  o << "Evaluation on " << dataset << ", split " << split << ": " << pairs << " pairs x " << samples << " sample(s)\n\n";

  o << "Table 1 (methods; main setting)\n\n| Method |" << cols << "\n|---|" << rule << "\n";
  for (const auto& r : runs)
    if (r.main) {
      std::string setting = r.method == "joint" ? "" : r.slerp_window > 0 ? "" : " (no Slerp)";
      o << "| " << run_name(r) << setting << " |" << ape_ave_cells(r.ape_ave) << "\n";
    }

  // Table 2: per TEACH/Independent model, the no-Slerp runs with and without alignment.
  o << "\nTable 2 (Slerp and alignment; transition distance in m)\n\n| Method | Transition w/ align. | Transition w/out align. |"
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
      o << "| " << run_name(r) << " (one pass, not in the paper) | n/a | " << fmt(r.transition) << " |" << ape_ave_cells(r.ape_ave) << "\n";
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
    for (auto* r : teach_main) o << "| " << r->hist_frames << " (" << r->label << ") |" << ape_ave_cells(r->ape_ave) << "\n";
  }

  o << "\nJerk around the transition (30-frame window; m / frame^3 at 30 fps; ground-truth Peak Jerk " << fmt(gt_peak_jerk, 4)
    << ")\n\n| Run | Slerp W | Alignment | Peak Jerk | AUJ |\n|---|---|---|---|---|\n";
  for (const auto& r : runs)
    o << "| " << run_name(r) << " | " << r.slerp_window << " | " << r.align << " | " << fmt(r.peak_jerk, 4) << " | "
      << fmt(r.auj, 4) << " |\n";
  return o.str();
}

}  // namespace teach::eval
