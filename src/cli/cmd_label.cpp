// teach label: frame-level action labels for a BVH corpus (docs/LABELS.md): the per-clip segment
// table that `teach prepare --segments` reads, a summary of it, and the per-frame agreement with
// human labels.
#include <cstdio>
#include <map>

#include "cli/commands.h"
#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/prepare/label_corpus.h"

namespace teach::cli {

Command register_label(CLI::App& app) {
  auto* sub = app.add_subcommand("label", "Frame-level action labels for a BVH corpus (docs/LABELS.md)");
  struct Opts {
    std::vector<std::string> labels, human, checks;
    std::string rigs, out, report, signals;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--bvh-labels", o->labels, "labels.tsv of a BVH corpus (as teach prepare); repeatable")->required();
  sub->add_option("--rigs", o->rigs, "Folder of rig maps <rig>.json (default: the rigs/ of teach's data folder)");
  sub->add_option("--human", o->human,
                  "Human frame-level labels (file, start_frame, end_frame, text) that replace the segmenter's for "
                  "their clips, after being scored; repeatable");
  sub->add_option("--check", o->checks,
                  "Human labels only scored against (e.g. BABEL's: they never reach the table); repeatable");
  sub->add_option("--out", o->out, "Segment table to write (.tsv)")->required();
  sub->add_option("--report", o->report, "Also write the summary and the agreement as markdown");
  sub->add_option("--signals", o->signals,
                  "Also write each clip's signal quantiles (speed, turn rate, pelvis, feet, wrists) as TSV: what the "
                  "thresholds are derived from");
  sub->add_flag("--quiet", o->quiet, "No per-clip lines");
  return {sub, [o] {
            prepare::LabelCorpusOptions opt;
            opt.corpus.labels.assign(o->labels.begin(), o->labels.end());
            opt.corpus.rigs_dir = o->rigs.empty() ? data_dir() / "rigs" : std::filesystem::path(o->rigs);
            opt.human.assign(o->human.begin(), o->human.end());
            opt.checks.assign(o->checks.begin(), o->checks.end());
            const auto res = prepare::label_corpus(opt);
            std::string md;
            char buf[512];
            int kept = 0;
            for (const auto& r : res.report) {
              kept += r.kept;
              if (!r.kept) std::printf("  skipped %s: %s\n", r.name.c_str(), r.reason.c_str());
            }
            // Seconds and segments per label, and per source.
            std::map<std::string, std::pair<double, int>> per_label;
            std::map<std::string, double> per_source;
            std::map<std::string, int> per_clip;
            for (const auto& s : res.segments) {
              const double sec = double(s.end - s.begin) / 30.0;
              auto& e = per_label[s.label];
              e.first += sec, ++e.second;
              per_source[std::string(to_string(s.source))] += sec;
              ++per_clip[s.clip];
            }
            std::vector<std::pair<std::string, std::pair<double, int>>> rows(per_label.begin(), per_label.end());
            std::stable_sort(rows.begin(), rows.end(),
                             [](const auto& a, const auto& b) { return a.second.first > b.second.first; });
            int actions = 0;
            for (const auto& [clip, kind] : res.kinds) actions += kind == prepare::ClipTextKind::actions;
            std::snprintf(buf, sizeof buf,
                          "clips %d labelled (%d of them lists of actions, %d with a specific text), %zu segments, "
                          "%zu labels\n",
                          kept, actions, int(res.kinds.size()) - actions, res.segments.size(), per_label.size());
            md += buf;
            md += "\n| label | primitive | segments | seconds |\n|---|---|---|---|\n";
            for (const auto& [label, e] : rows) {
              std::snprintf(buf, sizeof buf, "| %s | %s | %d | %.1f |\n", label.c_str(),
                            std::string(to_string(prepare::primitive_of(label))).c_str(), e.second, e.first);
              md += buf;
            }
            md += "\nseconds by source:";
            for (const auto& [src, sec] : per_source) {
              std::snprintf(buf, sizeof buf, " %s %.1f;", src.c_str(), sec);
              md += buf;
            }
            md += "\n";
            for (const auto& [path, a] : res.agreement) {
              std::snprintf(buf, sizeof buf, "\n### Agreement with %s (%lld clips)\n\nThe segmenter alone:\n\n",
                            path.c_str(), (long long)a.clips);
              md += buf;
              md += prepare::agreement_markdown(res.agreement_segmenter.at(path));
              if (!a.frames.empty()) {
                md += "\nThe merged labels (what trains: clip texts and human labels in):\n\n";
                md += prepare::agreement_markdown(a);
              }
            }
            std::fputs(md.c_str(), stdout);
            prepare::write_segment_table(o->out, res.segments);
            std::printf("wrote %s: %zu segments of %d clips\n", o->out.c_str(), res.segments.size(), kept);
            if (!o->signals.empty()) {
              prepare::write_signal_table(o->signals, res.signals);
              std::printf("wrote %s\n", o->signals.c_str());
            }
            if (!o->report.empty()) {
              write_file_atomic(o->report, md);
              std::printf("wrote %s\n", o->report.c_str());
            }
            return 0;
          }};
}

}  // namespace teach::cli
