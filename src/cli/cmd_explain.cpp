// teach explain: for each prompt, the training texts of the model nearest to it and whether the
// model knows it (docs/EXPLAIN.md); --vocabulary lists what the model was trained on.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "teach/teach.hpp"

namespace teach::cli {

Command register_explain(CLI::App& app) {
  auto* sub = app.add_subcommand("explain",
                                 "Which training texts are nearest to each prompt, and whether the model knows it: "
                                 "teach explain \"walk forward\" \"sit down\"");
  struct Opts {
    std::vector<std::string> prompts;
    std::string model = default_model_path().string(), text_model;
    bool json = false, vocabulary = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("PROMPT", o->prompts, "Texts as given to teach generate");
  sub->add_option("--model,-m", o->model, "Model file (.safetensors)")->capture_default_str();
  add_text_encoder_option(sub, &o->text_model);
  sub->add_flag("--json", o->json,
                "One JSON array of reports (prompt, verdict, nearest: text, similarity, pairs, seconds)");
  sub->add_flag("--vocabulary", o->vocabulary, "List the model's training texts (pairs, seconds) instead");
  return {sub, [o] {
            if (o->vocabulary) {
              if (!o->prompts.empty()) throw Error("explain: give prompts or --vocabulary, not both");
              const auto vocab = model_vocabulary(o->model);
              if (vocab.empty()) throw Error("explain: model " + o->model + " carries no training vocabulary");
              std::printf("pairs seconds  text\n");
              for (const auto& e : vocab)
                std::printf("%5lld %7.1f  %s\n", (long long)e.pairs, e.seconds, e.text.c_str());
              return 0;
            }
            if (o->prompts.empty()) throw Error("explain: give one or more prompts (or --vocabulary)");
            LoadOptions lo;
            lo.text_encoder_dir = o->text_model;
            const auto reports = Model::load(o->model, lo).explain(o->prompts);
            if (o->json) {
              auto j = nlohmann::json::array();
              for (const auto& r : reports) j.push_back(nlohmann::json::parse(json_of(r)));
              std::cout << j.dump(2) << "\n";
              return 0;
            }
            for (size_t i = 0; i < reports.size(); ++i) {
              const auto& r = reports[i];
              std::printf("%s'%s': %s\n", i ? "\n" : "", r.prompt.c_str(), name_of(r.verdict).c_str());
              if (!r.absent.empty())
                std::printf("  absent: the training data has no recordings of '%s'\n", r.absent.c_str());
              for (const auto& t : r.nearest) {
                std::printf("  %.3f  %s (%lld pair%s, %.1f s", t.similarity, t.text.c_str(), (long long)t.pairs,
                            t.pairs == 1 ? "" : "s", t.seconds);
                if (!t.paraphrase_of.empty()) std::printf("; a paraphrase of '%s'", t.paraphrase_of.c_str());
                std::printf(")\n");
              }
            }
            std::printf("\n(known: similarity >= %.2f, near: >= %.2f, far: below; docs/EXPLAIN.md)\n", kKnownSimilarity,
                        kNearSimilarity);
            return 0;
          }};
}

}  // namespace teach::cli
