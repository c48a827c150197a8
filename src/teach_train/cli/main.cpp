// teach-train: the LibTorch half of teach. `train` trains TEACH, Independent or Joint models and
// writes the model files the torch-free `teach` reads; `convert` turns a teach 0.1 model.pt
// into such a file; `vocabulary` gives a model file the training vocabulary of its dataset;
// `import-official` imports the authors' released checkpoint (import_official_cmd.cpp).
// Every failure is one line on stderr and a non-zero exit.
#include <torch/torch.h>
#include <CLI/CLI.hpp>

#include <iostream>

#include "teach/core/error.h"
#include "teach/data/dataset.h"
#include "teach/runtime/runtime.h"
#include "teach/text/text_encoder.h"
#include "teach_train/import/add_vocabulary.h"
#include "teach_train/import/convert_v1.h"
#include "teach_train/train/device.h"
#include "teach_train/train/distributed.h"
#include "teach_train/train/launcher.h"
#include "teach_train/train/trainer.h"

namespace teach::train {
std::function<int()> register_import_official(CLI::App& app);  // import_official_cmd.cpp
}

namespace {

using teach::Error;

// `args` (this process's argv) are what --nproc starts again in each rank.
std::function<int()> register_train(CLI::App& app, const std::vector<std::string>& args) {
  auto* sub = app.add_subcommand("train", "Train a TEACH, Independent or Joint model on a prepared dataset");
  struct Opts {
    std::string config, data, out, text_model, device, precision;
    std::vector<std::string> sets;
    bool resume = false, quiet = false;
    int nproc = 1;
    double timeout = 120;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--config", o->config, "Training config JSON (configs/*.json)")->required();
  sub->add_option("--set", o->sets, "Override a config value: key=value, dotted for nesting (model.latent_dim=64)");
  sub->add_option("--data", o->data, "Dataset file from teach prepare")->required();
  sub->add_option("--out", o->out, "Run folder (checkpoint.pt, metrics.jsonl, model.safetensors)")->required();
  sub->add_option("--text-model", o->text_model, "Universal Sentence Encoder Lite folder (default: the setup cache)");
  sub->add_flag("--resume", o->resume, "Continue from OUT/checkpoint.pt");
  sub->add_flag("--quiet", o->quiet, "No progress bar");
  sub->add_option("--device", o->device, "cpu, cuda or cuda:N (default: the config's, else cpu)");
  sub->add_option("--precision", o->precision, "fp32 or bf16 (bf16: CUDA only)");
  sub->add_option("--nproc", o->nproc, "Data-parallel ranks to start on this machine (torchrun's variables otherwise)")
      ->check(CLI::Range(1, 256));
  sub->add_option("--timeout", o->timeout, "Seconds a rank waits for the others before it stops (default 120)")
      ->check(CLI::Range(0.1, 86400.0));
  return [sub, o, args] {
    if (!sub->parsed()) return -1;
    auto sets = o->sets;
    if (!o->device.empty()) sets.push_back("device=" + o->device);
    if (!o->precision.empty()) sets.push_back("precision=" + o->precision);
    auto cfg = teach::train::load_train_config(o->config, sets);
    const auto timeout = std::chrono::milliseconds(int64_t(o->timeout * 1000));
    if (o->nproc > 1) {
      std::vector<std::string> rank_args;
      for (size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--nproc")
          ++i;
        else if (args[i].rfind("--nproc=", 0) != 0)
          rank_args.push_back(args[i]);
      }
      return teach::train::launch_ranks(o->nproc, rank_args, timeout);
    }
    // The world, the device and the other ranks are checked before the data is read.
    const auto world = teach::train::world_from_env();
    teach::train::resolve_device(cfg.device, cfg.precision, world.local_rank);
    std::unique_ptr<teach::train::ProcessGroup> group;
    if (world.world_size > 1)
      group = std::make_unique<teach::train::ProcessGroup>(world, cfg.device.kind == teach::train::DeviceKind::cuda,
                                                           timeout);
    // The frames stay in the file: ranks on one machine share its pages instead of each holding a copy.
    const auto ds = teach::data::load_dataset(o->data, teach::data::FrameStorage::in_file);
    auto text = teach::text::make_default_text_encoder(o->text_model);
    teach::train::Trainer trainer(cfg, ds, text, o->out, group.get());
    trainer.run(o->resume, !o->quiet);
    if (world.rank == 0) std::cout << "wrote " << o->out << "/model.safetensors\n";
    return 0;
  };
}

std::function<int()> register_convert(CLI::App& app) {
  auto* sub =
      app.add_subcommand("convert", "Convert a teach 0.1 model.pt into a model file (.safetensors) that teach reads");
  auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
  sub->add_option("MODEL_PT", *in, "teach 0.1 model file (LibTorch archive)")->required();
  sub->add_option("--out,-o", *out, "Output .safetensors")->required();
  return [sub, in, out] {
    if (!sub->parsed()) return -1;
    teach::train::convert_v1_model(*in, *out);
    std::cout << "wrote " << *out << "\n";
    return 0;
  };
}

std::function<int()> register_vocabulary(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "vocabulary", "Give a model file the training vocabulary of the dataset it was trained on (no retraining)");
  struct Opts {
    std::string model, data, out, text_model;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("MODEL", o->model, "Model file (.safetensors)")->required();
  sub->add_option("--data", o->data, "The dataset file from teach prepare it was trained on")->required();
  sub->add_option("--out,-o", o->out, "Output .safetensors (default: MODEL, replaced atomically)");
  sub->add_option("--text-model", o->text_model, "Universal Sentence Encoder Lite folder (default: the setup cache)");
  return [sub, o] {
    if (!sub->parsed()) return -1;
    const auto ds = teach::data::load_dataset(o->data);
    const auto text = teach::text::make_default_text_encoder(o->text_model);
    const std::string out = o->out.empty() ? o->model : o->out;
    teach::train::add_vocabulary(o->model, out, ds, *text);
    std::cout << "wrote " << out << "\n";
    return 0;
  };
}

}  // namespace

int main(int argc, char** argv) {
  // Run by `teach train` as "teach": errors then read as the teach command's own.
  const std::string prog = argc > 0 && std::string(argv[0]) == "teach" ? "teach" : "teach-train";
  CLI::App app{"teach-train: training and model conversion for teach (LibTorch)", "teach-train"};
  app.require_subcommand(1, 1);
  const std::vector<std::string> args(argv, argv + argc);
  std::vector<std::function<int()>> commands = {register_train(app, args), register_convert(app),
                                                register_vocabulary(app), teach::train::register_import_official(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << prog << ": error: " << e.what() << " (see " << prog << (prog == "teach" ? " train" : "")
              << " --help)\n";
    return 2;
  }
  try {
    const int threads = teach::configure_runtime();
    at::set_num_threads(threads);  // torch's intra-op threads default to 1 on these VMs
    for (auto& run : commands)
      if (int rc = run(); rc >= 0) return rc;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << prog << ": error: " << e.what() << "\n";
    return 1;
  }
}
