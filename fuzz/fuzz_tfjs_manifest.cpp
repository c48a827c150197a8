// TensorFlow.js model.json: the manifest checks TfjsWeights::load makes before it reads any
// shard (teach/formats/tfjs_manifest.h). The packed layout of what is accepted must be
// consistent: tensors follow one another and each takes 4 bytes per element.
#include "fuzz_util.h"
#include "teach/formats/tfjs_manifest.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::text;
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json j;
  if (!teach::fuzz::refused_cleanly([&] { j = parse_tfjs_model_json(text, "fuzz/model.json"); })) return 0;
  size_t gi = 0;
  for (const auto& group : j["weightsManifest"]) {
    const std::string gwhere = "fuzz/model.json: weightsManifest[" + std::to_string(gi++) + "]";
    if (!teach::fuzz::refused_cleanly([&] { check_tfjs_group(group, gwhere); })) return 0;
    for (const auto& p : group["paths"])
      if (!teach::fuzz::refused_cleanly([&] { (void)tfjs_shard_path(p, gwhere); })) return 0;
    size_t need = 0;
    std::vector<TfjsTensorSpec> specs;
    if (!teach::fuzz::refused_cleanly([&] { specs = tfjs_group_tensors(group, "fuzz/model.json", gwhere, need); }))
      return 0;
    size_t at = 0;
    for (const auto& s : specs) {
      if (s.offset != at) teach::fuzz::invariant_failed("tensors are not packed one after another");
      unsigned __int128 elems = 1;
      for (int64_t d : s.shape) elems *= (unsigned __int128)d;
      if (elems * 4 != s.nbytes) teach::fuzz::invariant_failed("a tensor's byte count is not 4 per element");
      at += s.nbytes;
      if (at < s.nbytes || at > need) teach::fuzz::invariant_failed("tensors overrun the group's byte count");
    }
    if (at != need) teach::fuzz::invariant_failed("the group's byte count is not the sum of its tensors");
    if (!teach::fuzz::refused_cleanly([&] { check_tfjs_shard_bytes(need, need, gwhere); }))
      teach::fuzz::invariant_failed("exactly the bytes needed were refused");
    teach::fuzz::refused_cleanly([&] { check_tfjs_shard_bytes(need + 1, need, gwhere); });
  }
  return 0;
}
