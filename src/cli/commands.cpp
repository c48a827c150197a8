#include "cli/commands.h"

namespace teach::cli {

std::vector<Command> register_commands(CLI::App& app) {
  return {register_generate(app),    register_render(app),  register_stats(app), register_retarget(app),
          register_babel_pairs(app), register_prepare(app), register_train(app), register_text_similarity(app),
          register_eval(app),        register_explain(app), register_serve(app)};
}

}  // namespace teach::cli
