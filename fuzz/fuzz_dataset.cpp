// Dataset files: load_dataset on an arbitrary npz. Random bytes almost never carry the right
// checksum, so each input is also checked a second time with its checksum recomputed, which
// lets the fuzzer reach the structural checks behind it.
#include "fuzz_util.h"
#include "teach/data/dataset.h"
#include "teach/formats/npy.h"

using namespace teach::formats;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::data;
  static const auto path = teach::fuzz::scratch_file(".npz");
  teach::fuzz::write_bytes(path, data, size);
  teach::fuzz::refused_cleanly([&] { (void)load_dataset(path); });
  NpyMap m;
  if (!teach::fuzz::refused_cleanly([&] { m = load_npz(path); })) return 0;
  auto it = m.find("meta");
  if (it == m.end() || !it->second.is_string()) return 0;
  std::string meta_text;
  if (!teach::fuzz::refused_cleanly([&] { meta_text = it->second.scalar_string(); })) return 0;
  auto meta = nlohmann::json::parse(meta_text, nullptr, false);
  if (!meta.is_object()) return 0;
  meta["checksum"] = std::to_string(dataset_checksum(m));
  it->second = NpyArray::from_unicode({}, std::vector<std::string>{meta.dump()});
  it->second.name = "meta";
  Dataset ds;
  if (!teach::fuzz::refused_cleanly([&] { ds = parse_dataset(m, "fuzz.npz"); })) return 0;
  if (int64_t(ds.rot6d.size()) != ds.total_frames() * 132) teach::fuzz::invariant_failed("rot6d size");
  for (const auto& p : ds.pairs)
    if (p.clip < 0 || size_t(p.clip) >= ds.clips.size() || p.b_end > ds.clips[p.clip].frames)
      teach::fuzz::invariant_failed("a pair outside its clip was accepted");
  return 0;
}
