// BABEL json: parse_babel on arbitrary text, then the TEACH pair extraction and its stats on
// whatever it accepts.
#include "fuzz_util.h"
#include "teach/data/babel.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::data;
  const std::string text(reinterpret_cast<const char*>(data), size);
  BabelFile file;
  if (!teach::fuzz::refused_cleanly([&] { file = parse_babel(text, "fuzz.json"); })) return 0;
  BabelPairSet set;
  if (!teach::fuzz::refused_cleanly([&] { set = babel_pairs(file); })) return 0;
  for (const auto& p : set.pairs) {
    if (p.a.end != p.transition.begin || p.transition.end != p.b.begin)
      teach::fuzz::invariant_failed("a pair does not tile");
    (void)accepted(p, kTrainLimits);
  }
  (void)stats_to_json(set.stats).dump();
  return 0;
}
