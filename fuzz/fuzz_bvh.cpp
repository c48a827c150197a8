// BVH reader: parse_bvh on arbitrary text; what it accepts must format and parse back to the
// same structure, and forward kinematics must run on it.
#include "fuzz_util.h"
#include "teach/formats/bvh.h"

using namespace teach::formats;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  teach::formats::Bvh bvh;
  if (!teach::fuzz::refused_cleanly([&] { bvh = teach::formats::parse_bvh(text, "fuzz.bvh"); })) return 0;
  for (int64_t f = 0; f < std::min<int64_t>(bvh.frames, 2); ++f) (void)teach::formats::bvh_global_positions(bvh, f);
  std::string again;
  if (!teach::fuzz::refused_cleanly([&] { again = teach::formats::format_bvh(bvh); })) return 0;
  teach::formats::Bvh back;
  if (!teach::fuzz::refused_cleanly([&] { back = teach::formats::parse_bvh(again, "fuzz-again.bvh"); }))
    teach::fuzz::invariant_failed("format_bvh wrote a file that parse_bvh refuses");
  if (back.joints.size() != bvh.joints.size() || back.frames != bvh.frames || back.num_channels() != bvh.num_channels())
    teach::fuzz::invariant_failed("format_bvh round trip changed the structure");
  for (size_t j = 0; j < bvh.joints.size(); ++j)
    if (back.joints[j].name != bvh.joints[j].name || back.joints[j].parent != bvh.joints[j].parent ||
        back.joints[j].channels != bvh.joints[j].channels ||
        back.joints[j].end_site.has_value() != bvh.joints[j].end_site.has_value())
      teach::fuzz::invariant_failed("format_bvh round trip changed a joint");
  return 0;
}
