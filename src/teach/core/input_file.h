// The one way teach opens a file it reads. A reader names the kind of input; the rules are the
// same for all (docs/INPUTS.md has the table of limits):
// - only regular files: a FIFO, a device or a directory is refused at once, before any byte is
//   read (the open does not block, so a FIFO without a writer cannot hang it);
// - the size is checked against the kind's limit before reading, so /dev/zero, a sparse 4 GiB
//   file or a stray video cannot make teach allocate what the file claims;
// - "-" is standard input where a command accepts it: read until end of file, stopping with
//   an error at the kind's limit (a pipe is fine; it may of course wait for its writer);
// - text kinds stop at the first invalid UTF-8 sequence or NUL byte, naming its line.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace teach {

enum class InputKind : uint8_t {
  prompts,       // generate --input (text # seconds lines, CSV, JSON)
  label_table,   // prepare --bvh-labels
  config,        // train --config
  rig_map,       // data/rigs/*.json
  statistics,    // feature statistics TSV
  text_encoder,  // the text encoder's text files (USE-Lite's JSON; DistilBERT's config.json, vocab.txt)
  viewer_asset,  // three.js for the HTML viewer
  run_log,       // metrics.jsonl of a training run
  bvh,
  babel_json,
  numpy,          // .npz and .npy: AMASS clips, datasets, results
  model,          // .safetensors model files
  weight_shard,   // the text encoder's weights (tfjs shards, DistilBERT's model.safetensors)
  checkpoint,     // LibTorch archives (checkpoint.pt, teach 0.1 model.pt)
  torch_archive,  // Python torch.save files (released checkpoint, rfeats_*.pt, pytorch_model.bin)
};

struct InputLimit {
  const char* what;    // the kind's name in errors ("prompt file")
  uint64_t max_bytes;  // the largest file accepted
  bool text;           // UTF-8 without NUL bytes
};

const InputLimit& input_limit(InputKind kind);

// "4 MiB", "1 GiB": how limits are written in errors and docs.
std::string byte_size_text(uint64_t bytes);

// An open regular file within its kind's limit, for readers that map it or read it in place.
class InputFile {
 public:
  InputFile(const std::filesystem::path& path, InputKind kind);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  int fd() const { return fd_; }
  uint64_t size() const { return size_; }

 private:
  int fd_ = -1;
  uint64_t size_ = 0;
};

// Checks the rules for a reader that hands the path to a library (libzip, LibTorch), which
// then opens it again.
void check_input_file(const std::filesystem::path& path, InputKind kind);

// The whole input, read under the rules above ("-": standard input).
std::string read_input(const std::filesystem::path& path, InputKind kind);

}  // namespace teach
