// teach-train import-official: the authors' released TEACH checkpoint into a teach model file
// (src/teach_train/import/import_official.h).
#include <CLI/CLI.hpp>

#include <functional>
#include <iostream>
#include <memory>

#include "teach_train/import/import_official.h"

namespace teach::train {

std::function<int()> register_import_official(CLI::App& app) {
  auto* sub = app.add_subcommand("import-official",
                                 "Import the authors' released TEACH checkpoint (Lightning .ckpt) with DistilBERT");
  struct Opts {
    std::string ckpt, distilbert, stats, out;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("CKPT", o->ckpt, "The released checkpoint (torch.save, with state_dict)")->required();
  sub->add_option("--distilbert", o->distilbert,
                  "Local distilbert-base-uncased folder (config.json, vocab.txt, model.safetensors or "
                  "pytorch_model.bin)")
      ->required();
  sub->add_option("--stats", o->stats, "Folder with the released rfeats_mean.pt and rfeats_std.pt")->required();
  sub->add_option("--out,-o", o->out, "Output model file (.safetensors)")->required();
  return [sub, o] {
    if (!sub->parsed()) return -1;
    const auto s = import_official(o->ckpt, o->distilbert, o->stats, o->out);
    std::cout << "imported " << s.parameters << " tensors (" << s.numbers << " numbers), dropped " << s.dropped
              << " keys; DistilBERT: " << s.distilbert_checked << " tensors of the checkpoint equal to "
              << o->distilbert << "'s\nwrote " << o->out << "\n";
    return 0;
  };
}

}  // namespace teach::train
