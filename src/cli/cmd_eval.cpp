// teach eval: the paper's metrics and tables for trained models on a prepared dataset.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/data/dataset.h"
#include "teach/eval/behaviour.h"
#include "teach/eval/evaluator.h"

namespace teach::cli {

Command register_eval(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "eval",
      "Score models on the pairs of a prepared dataset with the paper's metrics (APE, AVE, transition distance, "
      "Peak Jerk, AUJ) and print its Tables 1-3: teach eval --data ds.npz --model teach=models/teach/model.pt "
      "--model independent=models/independent/model.pt --model joint=models/joint/model.pt");
  struct Opts {
    std::string data, split = "val", align = "full", json, markdown, text_model;
    std::vector<std::string> models;
    int64_t samples = 1, slerp = 8, max_pairs = 0, faith_labels = 20, faith_samples = 5;
    double faith_seconds = 2;
    int jobs = 0;
    bool no_ground = false, behaviour = false;
    std::string paraphrases;
    int64_t behaviour_seeds = 5;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--data,-d", o->data,
                  "Dataset from teach prepare (with --behaviour: its labelled segments give the real pass rates)")
      ->required();
  sub->add_flag("--behaviour", o->behaviour,
                "Run the behaviour suite (docs/BEHAVIOUR.md) instead of the paper's tables: fixed prompts and "
                "compositions scored by kinematic checks, models side by side");
  sub->add_option("--behaviour-seeds", o->behaviour_seeds, "Samples per case of the behaviour suite")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->add_option("--paraphrases", o->paraphrases,
                  "With --behaviour: the paraphrase table whose held-out rows give the held-out column (default: "
                  "labels/paraphrases.tsv of teach's data folder)");
  sub->add_option("--model,-m", o->models, "LABEL=MODEL_FILE (repeatable; the method is read from the file)")
      ->required();
  sub->add_option("--split", o->split, "Pairs to score: val, train or all")
      ->check(CLI::IsMember({"val", "train", "all"}))
      ->capture_default_str();
  sub->add_option("--samples", o->samples, "Samples per pair (pair k, sample s uses seed k * samples + s)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->add_option("--slerp", o->slerp,
                  "Slerp window W of the main setting (0: no Slerp); Table 2 adds the no-Slerp runs")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  sub->add_option("--align", o->align, "Alignment of the main setting: full, translation or none")
      ->check(CLI::IsMember(names_of<Align>()))
      ->capture_default_str();
  sub->add_option("--max-pairs", o->max_pairs, "Score only the first N pairs (0: all)")->check(CLI::NonNegativeNumber);
  sub->add_option("--jobs,-j", o->jobs, "Pairs generated at once (0: one per hardware thread)")
      ->check(CLI::Range(0, 256));
  sub->add_option("--faith-texts", o->faith_labels,
                  "Text faithfulness over the N most frequent training texts (0: skip)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  sub->add_option("--faith-samples", o->faith_samples, "Samples per text for text faithfulness")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->add_option("--faith-seconds", o->faith_seconds, "Length of the faithfulness samples and reference windows")
      ->check(CLI::Range(0.5, 20.0))
      ->capture_default_str();
  sub->add_flag("--no-ground", o->no_ground, "Score the generated motion without foot grounding");
  sub->add_option("--json", o->json, "Write every number as JSON to this file");
  sub->add_option("--markdown", o->markdown, "Also write the tables to this markdown file");
  add_text_encoder_option(sub, &o->text_model);
  return {sub, [o] {
            std::vector<eval::EvalModel> models;
            for (const auto& m : o->models) {
              const auto eq = m.find('=');
              if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
                throw Error("eval: --model wants LABEL=MODEL_FILE, got '" + m + "'");
              models.push_back({m.substr(0, eq), m.substr(eq + 1)});
              if (!std::filesystem::exists(models.back().path))
                throw Error("eval: model file " + models.back().path.string() + " not found");
              check_input_file(models.back().path, InputKind::model);  // before the long dataset load
            }
            const auto ds = data::load_dataset(o->data);
            if (o->behaviour) {
              auto text = text::make_default_text_encoder(o->text_model);
              eval::BehaviourOptions bo;
              bo.seeds = o->behaviour_seeds;
              bo.ground = !o->no_ground;
              bo.paraphrases = o->paraphrases.empty() ? data_dir() / "labels" / "paraphrases.tsv"
                                                      : std::filesystem::path(o->paraphrases);
              std::vector<eval::BehaviourReport> reps;
              nlohmann::json all = nlohmann::json::array();
              for (const auto& m : models) {
                const generate::Generator gen(m.path, text);
                reps.push_back(eval::evaluate_behaviour(m.label, gen, &ds, bo));
                all.push_back(reps.back().to_json());
              }
              const std::string md = eval::behaviour_markdown(reps);
              std::cout << md << std::flush;
              if (!o->json.empty()) write_file_atomic(o->json, all.dump(2) + "\n");
              if (!o->markdown.empty()) write_file_atomic(o->markdown, md);
              return 0;
            }
            eval::EvalOptions opt;
            opt.split = o->split;
            opt.samples = o->samples;
            opt.slerp_window = o->slerp;
            opt.align = parse_align(o->align);
            opt.max_pairs = o->max_pairs;
            opt.jobs = o->jobs;
            opt.ground = !o->no_ground;
            opt.faith_labels = o->faith_labels;
            opt.faith_samples = o->faith_samples;
            opt.faith_frames = static_cast<int64_t>(std::lround(o->faith_seconds * ds.fps));
            const auto rep = eval::evaluate(ds, o->data, models, text::make_default_text_encoder(o->text_model), opt);
            const std::string md = rep.markdown();
            std::cout << md << std::flush;
            if (!o->json.empty()) write_file_atomic(o->json, rep.to_json().dump(2) + "\n");
            if (!o->markdown.empty()) write_file_atomic(o->markdown, md);
            std::fprintf(stderr, "eval: %lld pairs x %lld sample(s), %zu runs in %.1f s\n", (long long)rep.pairs,
                         (long long)rep.samples, rep.runs.size(), rep.seconds);
            return 0;
          }};
}

}  // namespace teach::cli
