// .npz reader: load_npz (libzip, stored and deflated members) on an arbitrary file, whole and
// with a member filter.
#include "fuzz_util.h"
#include "teach/formats/npy.h"

using namespace teach::formats;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::data;
  static const auto path = teach::fuzz::scratch_file(".npz");
  teach::fuzz::write_bytes(path, data, size);
  NpyMap all;
  const bool ok = teach::fuzz::refused_cleanly([&] { all = load_npz(path); });
  const std::string only[] = {"poses"};
  NpyMap some;
  const bool ok_some = teach::fuzz::refused_cleanly([&] { some = load_npz(path, only); });
  if (ok && !ok_some) teach::fuzz::invariant_failed("a member filter made a readable npz unreadable");
  if (ok && some.size() != all.count("poses")) teach::fuzz::invariant_failed("the member filter lost a member");
  return 0;
}
