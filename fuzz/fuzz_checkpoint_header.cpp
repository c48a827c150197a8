// Checkpoint and model-file headers (teach_train/train/checkpoint_header.h). The input is the
// records the torch archive would hold, separated by NUL bytes:
//   kind ("checkpoint" or anything else: model) \0 format \0 version \0 config JSON \0 meta JSON
// A missing field is an absent record; a version that is not a decimal integer is a record of
// the wrong type.
#include <charconv>
#include <optional>

#include "fuzz_util.h"
#include "teach_train/train/checkpoint_header.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::train;
  std::vector<std::string> f(1);
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == 0 && f.size() < 5)
      f.emplace_back();
    else
      f.back() += char(data[i]);
  }
  auto field = [&](size_t i) -> std::optional<std::string> {
    if (i < f.size()) return f[i];
    return std::nullopt;
  };
  const bool checkpoint = f[0] == "checkpoint";
  ArchiveHeader h;
  h.format = field(1);
  if (auto v = field(2)) {
    int64_t n = 0;
    auto [p, ec] = std::from_chars(v->data(), v->data() + v->size(), n);
    if (ec == std::errc() && p == v->data() + v->size()) h.version = n;
  }
  const std::string path = checkpoint ? "fuzz/checkpoint.pt" : "fuzz/model.pt";
  const char* format = checkpoint ? kCheckpointFormat : kModelFormatV1;
  teach::fuzz::refused_cleanly([&] { check_archive_header(h, format, checkpoint ? "checkpoint" : "model", path); });
  if (checkpoint) {
    TrainConfig c;
    if (teach::fuzz::refused_cleanly([&] { c = checkpoint_config(field(3), path); })) {
      // What a checkpoint accepts must survive its own round trip (resume compares configs).
      TrainConfig back;
      if (!teach::fuzz::refused_cleanly([&] { back = TrainConfig::from_json(c.to_json()); }))
        teach::fuzz::invariant_failed("an accepted train config does not read back");
      if (back.to_json() != c.to_json()) teach::fuzz::invariant_failed("train config round trip changed it");
    }
  } else {
    teach::model::ModelConfig c;
    if (teach::fuzz::refused_cleanly([&] { c = model_file_config(field(3), path); })) {
      teach::model::ModelConfig back;
      if (!teach::fuzz::refused_cleanly([&] { back = teach::model::ModelConfig::from_json(c.to_json()); }))
        teach::fuzz::invariant_failed("an accepted model config does not read back");
      if (back.to_json() != c.to_json()) teach::fuzz::invariant_failed("model config round trip changed it");
    }
    if (auto meta = field(4)) teach::fuzz::refused_cleanly([&] { (void)model_file_meta(*meta, path); });
  }
  return 0;
}
