// The teach command line: a thin front end over libteach's public API. Every failure is one
// line on stderr and a non-zero exit.
#include <CLI/CLI.hpp>

#include <iostream>

#include "cli/commands.h"
#include "teach/teach.hpp"

int main(int argc, char** argv) {
  CLI::App app{"teach: compose 3D human motion from a sequence of text instructions (TEACH, 3DV 2022)", "teach"};
  app.require_subcommand(0, 1);
  bool version = false;
  app.add_flag("--version", version, "Print the version, the inference kernels and the thread count");
  std::vector<teach::cli::Command> commands = teach::cli::register_commands(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help prints and exits 0; a usage error is one line like every other error.
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "teach: error: " << e.what() << " (see teach --help)\n";
    return 2;
  }
  try {
    teach::configure_process();
    if (version) {
      std::cout << teach::runtime_report();
      return 0;
    }
    for (auto& c : commands)
      if (c.app->parsed()) return c.run();
    std::cout << app.help();
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "teach: error: " << e.what() << "\n";
    return 1;
  }
}
