// teach-train import-official: the authors' released TEACH checkpoint (a PyTorch Lightning
// .ckpt written by torch.save: `state_dict` under the released parameter names, and
// `hyper_parameters`, `epoch`, `global_step` when Lightning wrote them) with the released
// feature statistics (rfeats_mean.pt, rfeats_std.pt) into a teach model file that names
// DistilBERT as its text encoder (docs/MODEL_PARAMETERS.md, "What is in a released checkpoint").
// Dropped: textencoder.motionTransEncoder.* (never called), the *.sequence_pos_encoding.pe
// buffers (computed) and textencoder.text_model.* (the frozen DistilBERT, which must equal the
// --distilbert folder's weights). The configuration comes from the shapes (num_heads and
// hist_frames from hyper_parameters when they hold them, else the released 4 and 5); every
// other key set or shape is refused in one line.
#pragma once

#include <filesystem>

namespace teach::train {

struct ImportSummary {
  int64_t parameters = 0, numbers = 0;  // copied
  int64_t dropped = 0;                  // keys left out
  int64_t distilbert_checked = 0;       // text_model tensors compared with the folder's
  double distilbert_max_diff = 0;
};

ImportSummary import_official(const std::filesystem::path& ckpt, const std::filesystem::path& distilbert_dir,
                              const std::filesystem::path& stats_dir, const std::filesystem::path& out);

}  // namespace teach::train
