#include "cli/commands.h"

namespace teach::cli {

std::vector<Command> register_commands(CLI::App& app) {
  return {register_generate(app),        register_render(app),  register_stats(app),   register_retarget(app),
          register_babel_pairs(app),     register_prepare(app), register_label(app),   register_train(app),
          register_text_similarity(app), register_eval(app),    register_explain(app), register_serve(app),
          register_web_export(app)};
}

void add_text_encoder_option(CLI::App* sub, std::string* dir) {
  sub->add_option("--text-encoder,--text-model", *dir,
                  "Text encoder folder: DistilBERT (config.json, vocab.txt, model.safetensors) for the released "
                  "TEACH model, or Universal Sentence Encoder Lite (default: the setup cache)");
}

}  // namespace teach::cli
