// The evaluation report: its JSON form and the markdown tables (the paper's Tables 1-3 and
// the rest of what evaluate() measured).
#include <algorithm>
#include <cstdio>
#include <set>
#include <sstream>

#include "teach/eval/evaluator.h"

namespace teach::eval {
namespace {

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

nlohmann::json plausibility_json(const Plausibility& p) {
  return {{"foot_skating_mps", p.skating},
          {"foot_contact_fraction", p.contact_fraction},
          {"penetration_mean_m", p.penetration},
          {"penetration_max_m", p.penetration_max},
          {"mean_jerk", p.mean_jerk},
          {"root_speed_mps", p.root_speed},
          {"floating_fraction", p.floating_fraction},
          {"floating_mean_m", p.floating_mean}};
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
    nlohmann::json per = nlohmann::json::object(), per_heldout = nlohmann::json::object(),
                   taken = nlohmann::json::object(), amp = nlohmann::json::object();
    for (const auto& t : f.per_text) {
      per[t.text] = t.correct;
      if (t.heldout) per_heldout[t.text] = t.correct_heldout;
      taken[t.text] = t.taken_for;
      amp[t.text] = t.amplitude;
    }
    faith.push_back({{"label", f.label},
                     {"method", f.method},
                     {"samples", f.samples},
                     {"top1_all", f.samples ? double(f.correct_all) / double(f.samples) : 0.0},
                     {"heldout_samples", f.heldout_samples},
                     {"top1_heldout", f.heldout_samples ? double(f.correct_heldout) / double(f.heldout_samples) : 0.0},
                     {"top1_all_se", f.se_all},
                     {"top1_heldout_se", f.se_heldout},
                     {"correct_per_text", per},
                     {"correct_heldout_per_text", per_heldout},
                     {"taken_for_per_text", taken},
                     {"amplitude_per_text", amp}});
  }
  return {
      {"dataset", dataset},
      {"split", split},
      {"ground", ground},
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
        {"real_training_vs_heldout",
         {{"top1", real_train_vs_heldout},
          {"top1_se", real_train_vs_heldout_se},
          {"per_text", real_train_vs_heldout_per_text}}},
        {"real_amplitude", real_amplitude},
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
    << " sample(s), foot grounding " << (ground ? "on" : "off") << "\n\n";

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
       "frame^3) | Root speed (m/s) | Floating (> 2 cm for > 1 s) | Floating height (cm) |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  auto plaus_row = [&](const std::string& name, const Plausibility& p) {
    o << "| " << name << " | " << fmt(p.skating) << " | " << fmt(100 * p.contact_fraction, 1) << " % | "
      << fmt(100 * p.penetration, 2) << " | " << fmt(100 * p.penetration_max, 2) << " | " << fmt(p.mean_jerk, 4)
      << " | " << fmt(p.root_speed) << " | " << fmt(100 * p.floating_fraction, 1) << " % | "
      << fmt(100 * p.floating_mean, 2) << " |\n";
  };
  plaus_row("ground truth (real pairs)", gt_plausibility);
  for (const auto& r : runs)
    if (r.main) plaus_row(run_name(r), r.plausibility);

  if (!faithfulness.empty()) {
    const size_t K = faith_heldout_texts.size();
    auto rate = [](int64_t correct, int64_t n, double se) {
      return pct(correct, n) + (n ? " ± " + fmt(100 * se, 1) : "") + " (" + std::to_string(correct) + "/" +
             std::to_string(n) + ")";
    };
    o << "\nText faithfulness (top-1 nearest real window in pose-feature space; " << faith_texts.size()
      << " most frequent training texts x " << faith_samples << " samples of " << faith_frames
      << " frames; ± one standard error in points, over the texts, since a text's samples are much alike)\n\n"
      << "| Model | vs windows of every clip (" << faith_texts.size() << " texts, chance "
      << fmt(100.0 / double(faith_texts.size()), 1) << " %) | vs held-out windows only (" << K
      << " texts with held-out clips, chance " << (K ? fmt(100.0 / double(K), 1) + " %" : "n/a")
      << ") |\n|---|---|---|\n";
    for (const auto& f : faithfulness)
      o << "| " << f.label << " | " << rate(f.correct_all, f.samples, f.se_all) << " | "
        << rate(f.correct_heldout, f.heldout_samples, f.se_heldout) << " |\n";
    o << "| real held-out windows vs training clips' windows (classifier ceiling) | | "
      << pct(real_heldout_correct, real_heldout_windows) << " (" << real_heldout_correct << "/" << real_heldout_windows
      << ") |\n";
    if (!faith_heldout_texts.empty())
      o << "| real training windows vs held-out windows (a model that reproduced its training windows; texts "
           "weighted equally) | | "
        << fmt(100 * real_train_vs_heldout, 1) << " % ± " << fmt(100 * real_train_vs_heldout_se, 1) << " |\n";
    // Per text: what the samples were taken for (vs every clip) and how much they move against
    // the real windows (motion_amplitude, m), the sign of motion regressed to a text's mean.
    o << "\nPer text: the real windows' amplitude (motion_amplitude, m); per model: samples taken for the text, the "
         "samples' amplitude, what the others were taken for\n\n| text | "
         "real |";
    for (const auto& f : faithfulness) o << " " << f.label << " |";
    o << "\n|---|---|";
    for (size_t m = 0; m < faithfulness.size(); ++m) o << "---|";
    o << "\n";
    for (size_t k = 0; k < faith_texts.size(); ++k) {
      o << "| " << faith_texts[k] << " | " << fmt(k < real_amplitude.size() ? real_amplitude[k] : 0.0) << " |";
      for (const auto& f : faithfulness) {
        if (k >= f.per_text.size()) {
          o << " |";
          continue;
        }
        const auto& t = f.per_text[k];
        o << " " << t.correct << "/" << faith_samples << ", " << fmt(t.amplitude);
        std::vector<std::pair<int64_t, std::string>> wrong;
        for (const auto& [label, n] : t.taken_for)
          if (label != t.text) wrong.emplace_back(-n, label);
        std::sort(wrong.begin(), wrong.end());
        for (size_t w = 0; w < wrong.size(); ++w)
          o << (w ? "; " : ", as ") << wrong[w].second << " x" << -wrong[w].first;
        o << " |";
      }
      o << "\n";
    }
  }
  return o.str();
}

}  // namespace teach::eval
