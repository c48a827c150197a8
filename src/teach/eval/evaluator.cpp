#include "teach/eval/evaluator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <numeric>
#include <set>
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
  if (traits(method).one_pass) return {{0, Align::none, true}};  // no boundaries
  std::vector<Setting> s = {{opt.slerp_window, opt.align, true}};
  for (auto a : {Align::full, Align::none})
    if (!(opt.slerp_window == 0 && opt.align == a)) s.push_back({0, a, false});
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

JointSeq result_joints(const body::MotionResult& m) { return from_zup(m.joints.data(), m.frames); }

namespace {

// What every step of evaluate() shares: the loaded models, the pairs and their ground truth,
// the worker count and the progress bar.
struct EvalContext {
  const data::Dataset& ds;
  const std::vector<EvalModel>& models;
  const EvalOptions& opt;
  std::vector<std::unique_ptr<generate::Generator>> gens;
  std::vector<data::DatasetPair> pairs;
  std::vector<JointSeq> gt;  // per pair: the ground-truth joints of both actions
  std::vector<std::string> faith_texts;
  int workers = 1;
  std::unique_ptr<Progress> progress;
  int64_t done = 0;

  int64_t pair_count() const { return static_cast<int64_t>(pairs.size()); }
  int threads_per_generation() const { return workers > 1 ? 1 : default_threads(); }
};

struct Job {
  size_t model;
  Setting setting;
};

std::vector<Job> jobs_of(const EvalContext& c) {
  std::vector<Job> jobs;
  for (size_t i = 0; i < c.models.size(); ++i)
    for (const auto& s : settings_for(c.gens[i]->method(), c.opt)) jobs.push_back({i, s});
  return jobs;
}

// Step 1: checks, models, the pairs both actions of which every model can generate, every text
// encoded once (the workers then only read the cache), the ground truth.
EvalContext prepare(const data::Dataset& ds, const std::string& dataset_name, const std::vector<EvalModel>& models,
                    const std::shared_ptr<text::TextEncoder>& text, const EvalOptions& opt) {
  if (models.empty()) throw Error("no model to evaluate (give --model LABEL=FILE)");
  if (opt.samples < 1) throw Error("--samples must be at least 1, got " + std::to_string(opt.samples));
  if (opt.slerp_window < 0) throw Error("--slerp-window must be >= 0, got " + std::to_string(opt.slerp_window));
  std::set<std::string> labels;
  for (const auto& m : models)
    if (!labels.insert(m.label).second) throw Error("model label '" + m.label + "' given twice");

  EvalContext c{ds, models, opt, {}, {}, {}, {}, 1, nullptr, 0};
  int64_t min_frames = opt.slerp_window + 1;
  for (const auto& m : models) {
    c.gens.push_back(std::make_unique<generate::Generator>(m.path, text));
    const auto& cfg = c.gens.back()->model_config();
    min_frames = std::max(min_frames, cfg.past_frames() + 1);
  }
  c.pairs = eval_pairs(ds, opt.split, min_frames);
  if (opt.max_pairs > 0 && c.pair_count() > opt.max_pairs) c.pairs.resize(opt.max_pairs);
  if (c.pairs.empty())
    throw Error("dataset " + dataset_name + " has no " + opt.split + " pairs with both actions longer than " +
                std::to_string(min_frames - 1) + " frames");

  std::set<std::string> texts;
  for (const auto& p : c.pairs) {
    texts.insert(p.text_a), texts.insert(p.text_b);
    texts.insert(p.text_a + ", " + p.text_b);  // the Joint model's input
  }
  if (opt.faith_labels > 0) c.faith_texts = most_frequent_texts(ds, opt.faith_labels);
  texts.insert(c.faith_texts.begin(), c.faith_texts.end());
  for (const auto& t : texts) text->encode(t, default_threads());

  c.gt.resize(c.pairs.size());
  for (size_t k = 0; k < c.pairs.size(); ++k)
    c.gt[k] = clip_joints(ds, c.pairs[k].clip, c.pairs[k].a_begin, c.pairs[k].b_end);

  const int64_t PS = c.pair_count() * opt.samples;
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  c.workers = static_cast<int>(std::min<int64_t>(opt.jobs > 0 ? opt.jobs : hw, PS));
  const int64_t faith = static_cast<int64_t>(models.size() * c.faith_texts.size()) * opt.faith_samples;
  c.progress = std::make_unique<Progress>("eval", static_cast<int64_t>(jobs_of(c).size()) * PS + faith);
  return c;
}

// Step 2: one run (a model in one setting) over every pair and sample, and its metrics.
RunResult generation_run(EvalContext& c, const Job& job, EvalReport& rep) {
  const int64_t P = c.pair_count(), S = c.opt.samples;
  const auto& gen = *c.gens[job.model];
  std::vector<JointSeq> out(P * S);
  parallel_for(
      P * S, c.workers,
      [&](int64_t i) {
        const auto& p = c.pairs[i / S];
        generate::GenerateOptions g;
        g.slerp_window = job.setting.window;
        g.align = job.setting.align;
        g.seed = static_cast<uint64_t>(i);  // pair k, sample s: k * S + s
        g.ground = c.opt.ground;
        g.threads = c.threads_per_generation();
        const std::vector<teach::Action> actions = {{p.text_a, p.t_begin - p.a_begin}, {p.text_b, p.b_end - p.t_begin}};
        out[i] = result_joints(gen.generate(actions, g));
      },
      [&] { c.progress->update(++c.done, c.models[job.model].label); });

  RunResult r;
  r.label = c.models[job.model].label;
  r.method = std::string(to_string(gen.method()));
  r.hist_frames = gen.model_config().hist_frames;
  r.slerp_window = job.setting.window;
  r.align = r.method == "joint" ? "n/a" : std::string(to_string(job.setting.align));
  r.main = job.setting.main;
  ApeAveAccumulator acc;
  JerkAccumulator jerk;
  PlausibilityAccumulator plaus;
  double trans = 0;
  for (int64_t i = 0; i < P * S; ++i) {
    const auto& p = c.pairs[i / S];
    const auto& truth = c.gt[i / S];
    const int64_t len0 = p.t_begin - p.a_begin;
    acc.add(out[i], truth);
    plaus.add(out[i]);
    trans += transition_distance(out[i], len0);
    const int64_t T = std::min(out[i].frames, truth.frames);
    JointSeq g, t;
    g.frames = t.frames = T;
    g.xyz = canonicalize(out[i].head(T)).global;
    t.xyz = canonicalize(truth.head(T)).global;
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
  return r;
}

// Step 3, text faithfulness: real reference windows from the segments with the most frequent
// texts (every clip, and held-out clips only); then each model's single-action samples are
// classified against them.
void faithfulness(EvalContext& c, EvalReport& rep) {
  const auto& faith_texts = c.faith_texts;
  const int64_t FS = c.opt.faith_samples, FT = static_cast<int64_t>(faith_texts.size());
  if (FT == 0) return;
  const std::set<std::string> wanted(faith_texts.begin(), faith_texts.end());
  NearestNeighbour all, heldout, train_only;
  std::vector<std::pair<std::vector<double>, std::string>> heldout_windows, train_windows;
  std::map<std::string, std::pair<double, int64_t>> amplitude;  // text: sum, windows
  for (const auto& seg : c.ds.segments) {
    if (!wanted.count(seg.text)) continue;
    const bool val = c.ds.clips.at(seg.clip).val;
    const int64_t F = c.opt.faith_frames;
    for (auto [b, e] : windows_in(seg.begin, seg.end, F, F / 2, F / 2)) {
      auto f = pose_features(clip_joints(c.ds, seg.clip, b, e), c.ds.fps);
      auto& [sum, n] = amplitude[seg.text];
      sum += motion_amplitude(f), ++n;
      all.add(f, seg.text);
      if (val) {
        heldout.add(f, seg.text);
        heldout_windows.emplace_back(f, seg.text);
      } else {
        train_windows.emplace_back(f, seg.text);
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
  // And the held-out column's: the training windows of each held-out text against the held-out
  // windows, as a model that reproduced them would be scored.
  if (!rep.faith_heldout_texts.empty()) {
    std::map<std::string, std::pair<int64_t, int64_t>> hits;  // text: correct, windows
    for (const auto& [f, t] : train_windows) {
      if (!heldout_texts.count(t)) continue;
      auto& [correct, n] = hits[t];
      correct += heldout.classify(f) == t, ++n;
    }
    for (const auto& t : rep.faith_heldout_texts) {
      const auto [correct, n] = hits[t];
      rep.real_train_vs_heldout_per_text.push_back(n ? double(correct) / double(n) : 0.0);
    }
    const auto& r = rep.real_train_vs_heldout_per_text;
    rep.real_train_vs_heldout = std::accumulate(r.begin(), r.end(), 0.0) / double(r.size());
    rep.real_train_vs_heldout_se = standard_error_over_texts(r);
  }
  rep.faith_texts = faith_texts;
  for (const auto& t : faith_texts) {
    const auto& [sum, n] = amplitude[t];
    rep.real_amplitude.push_back(n ? sum / static_cast<double>(n) : 0.0);
  }
  rep.faith_samples = FS;
  rep.faith_frames = c.opt.faith_frames;
  for (size_t m = 0; m < c.models.size(); ++m) {
    std::vector<std::vector<double>> feats(FT * FS);
    parallel_for(
        FT * FS, c.workers,
        [&](int64_t i) {
          generate::GenerateOptions g;
          g.seed = 1000000 + static_cast<uint64_t>(i);  // text k, sample s: k * FS + s
          g.ground = c.opt.ground;
          g.threads = c.threads_per_generation();
          const auto motion = c.gens[m]->generate({{faith_texts[i / FS], c.opt.faith_frames}}, g);
          feats[i] = pose_features(result_joints(motion), motion.fps);
        },
        [&] { c.progress->update(++c.done, c.models[m].label + " faithfulness"); });
    FaithfulnessResult f;
    f.label = c.models[m].label;
    f.method = std::string(to_string(c.gens[m]->method()));
    for (int64_t k = 0; k < FT; ++k) {
      FaithfulText t;
      t.text = faith_texts[k];
      t.heldout = heldout_texts.count(t.text) > 0;
      for (int64_t s = 0; s < FS; ++s) {
        const auto& q = feats[k * FS + s];
        const std::string nearest = all.classify(q);
        t.correct += nearest == t.text;
        ++t.taken_for[nearest];
        t.amplitude += motion_amplitude(q) / static_cast<double>(FS);
        if (t.heldout) t.correct_heldout += heldout.classify(q) == t.text;
      }
      f.samples += FS;
      f.correct_all += t.correct;
      if (t.heldout) {
        f.heldout_samples += FS;
        f.correct_heldout += t.correct_heldout;
      }
      f.per_text.push_back(std::move(t));
    }
    std::vector<double> rate_all, rate_heldout;
    for (const auto& t : f.per_text) {
      rate_all.push_back(static_cast<double>(t.correct) / static_cast<double>(FS));
      if (t.heldout) rate_heldout.push_back(static_cast<double>(t.correct_heldout) / static_cast<double>(FS));
    }
    f.se_all = standard_error_over_texts(rate_all);
    f.se_heldout = standard_error_over_texts(rate_heldout);
    rep.faithfulness.push_back(f);
  }
}

// Step 4: the ground truth's own plausibility and transition distance, the reference rows.
void ground_truth(const EvalContext& c, EvalReport& rep) {
  PlausibilityAccumulator gt_plaus;
  for (const auto& g : c.gt) gt_plaus.add(g);
  rep.gt_plausibility = gt_plaus.result();
  for (size_t k = 0; k < c.pairs.size(); ++k)
    rep.gt_transition += transition_distance(c.gt[k], c.pairs[k].t_begin - c.pairs[k].a_begin);
  rep.gt_transition /= static_cast<double>(c.pairs.size());
}

}  // namespace

EvalReport evaluate(const data::Dataset& ds, const std::string& dataset_name, const std::vector<EvalModel>& models,
                    const std::shared_ptr<text::TextEncoder>& text, const EvalOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  EvalContext c = prepare(ds, dataset_name, models, text, opt);
  EvalReport rep;
  rep.dataset = dataset_name;
  rep.split = opt.split;
  rep.ground = opt.ground;
  rep.pairs = c.pair_count();
  rep.samples = opt.samples;
  for (const auto& job : jobs_of(c)) rep.runs.push_back(generation_run(c, job, rep));
  faithfulness(c, rep);
  c.progress->finish();
  ground_truth(c, rep);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace teach::eval
