// Each subcommand registers its options on the CLI11 app and returns what to run.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace teach::cli {

struct Command {
  CLI::App* app;
  std::function<int()> run;
};

std::vector<Command> register_commands(CLI::App& app);

// --text-encoder DIR (alias --text-model, its earlier name): the folder of the text encoder the
// model needs, DistilBERT or USE-Lite, told apart by its files (text/text_encoder.h).
void add_text_encoder_option(CLI::App* sub, std::string* dir);

// One registration function per subcommand file.
Command register_stats(CLI::App& app);
Command register_retarget(CLI::App& app);
Command register_babel_pairs(CLI::App& app);
Command register_prepare(CLI::App& app);
Command register_label(CLI::App& app);
Command register_train(CLI::App& app);
Command register_generate(CLI::App& app);
Command register_render(CLI::App& app);
Command register_text_similarity(CLI::App& app);
Command register_eval(CLI::App& app);
Command register_explain(CLI::App& app);
Command register_serve(CLI::App& app);
Command register_web_export(CLI::App& app);

}  // namespace teach::cli
