// teach train: TEACH, Independent or Joint from a prepared dataset, with a progress bar, a
// metrics log, periodic validation, atomic checkpoints and exact resumption.
#include <iostream>

#include "cli/commands.h"
#include "teach/core/error.h"
#include "teach/data/dataset.h"
#include "teach/text/text_encoder.h"
#include "teach/train/trainer.h"

namespace teach::cli {

Command register_train(CLI::App& app) {
  auto* sub = app.add_subcommand("train", "Train a TEACH, Independent or Joint model on a prepared dataset");
  struct Opts {
    std::string config, data, out, text_model;
    std::vector<std::string> sets;
    bool resume = false, quiet = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--config", o->config, "Training config JSON (configs/*.json)")->required();
  sub->add_option("--set", o->sets, "Override a config value: key=value, dotted for nesting (model.latent_dim=64)");
  sub->add_option("--data", o->data, "Dataset file from teach prepare")->required();
  sub->add_option("--out", o->out, "Run folder (checkpoint.pt, metrics.jsonl, model.pt)")->required();
  sub->add_option("--text-model", o->text_model, "Universal Sentence Encoder Lite folder (default: the setup cache)");
  sub->add_flag("--resume", o->resume, "Continue from OUT/checkpoint.pt");
  sub->add_flag("--quiet", o->quiet, "No progress bar");
  return {sub, [o] {
            auto cfg = train::load_train_config(o->config, o->sets);
            auto ds = data::load_dataset(o->data);
            auto text = text::make_default_text_encoder(o->text_model);
            train::Trainer trainer(cfg, ds, text, o->out);
            int64_t params = 0;
            for (const auto& p : trainer.model()->parameters()) params += p.numel();
            std::cerr << "train: " << cfg.method << ", " << params << " parameters, " << cfg.steps << " steps\n";
            trainer.run(o->resume, !o->quiet);
            std::cout << "wrote " << o->out << "/model.pt\n";
            return 0;
          }};
}

}  // namespace teach::cli
