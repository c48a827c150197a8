// teach train: training needs LibTorch, which the teach executable does not load; this
// subcommand runs `teach-train train ...` from the folder of the teach executable with the
// same arguments (teach-train --help lists them).
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "cli/commands.h"
#include "teach/core/error.h"

namespace teach::cli {

Command register_train(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "train", "Train a TEACH, Independent or Joint model (runs teach-train train; see teach train --help)");
  sub->prefix_command();  // every argument after `train`, --help included, goes to teach-train
  sub->set_help_flag();
  return {sub, [sub]() -> int {
            std::error_code ec;
            const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
            const auto exe = (ec ? std::filesystem::path(".") : self.parent_path()) / "teach-train";
            if (!std::filesystem::exists(exe))
              throw Error("train: " + exe.string() +
                          " not found: training runs in teach-train, which links LibTorch (build it with "
                          "cmake --build build --target teach_train_cli)");
            // argv[0] "teach": teach-train then names itself so in its messages.
            std::vector<std::string> args = {"teach", "train"};
            for (const auto& a : sub->remaining()) args.push_back(a);
            std::vector<char*> argv;
            for (auto& a : args) argv.push_back(a.data());
            argv.push_back(nullptr);
            ::execv(exe.c_str(), argv.data());
            throw Error("train: cannot run " + exe.string() + " (" + std::strerror(errno) + ")");
          }};
}

}  // namespace teach::cli
