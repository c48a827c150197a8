// .npy reader: read_npy on arbitrary bytes; an accepted array converts (or refuses cleanly)
// and serializes to an image that reads back to the same array.
#include <span>

#include "fuzz_util.h"
#include "teach/formats/npy.h"

using namespace teach::formats;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::data;
  NpyArray a;
  if (!teach::fuzz::refused_cleanly([&] { a = read_npy(std::span<const uint8_t>(data, size), "fuzz.npy"); })) return 0;
  if (a.data.size() != size_t(a.size()) * a.item_size)
    teach::fuzz::invariant_failed("data size != elements * item size");
  teach::fuzz::refused_cleanly([&] { (void)a.to_doubles(); });
  teach::fuzz::refused_cleanly([&] { (void)a.to_floats(); });
  teach::fuzz::refused_cleanly([&] { (void)a.to_int64s(); });
  teach::fuzz::refused_cleanly([&] { (void)a.to_strings(); });
  teach::fuzz::refused_cleanly([&] { (void)a.scalar_double(); });
  teach::fuzz::refused_cleanly([&] { (void)a.scalar_string(); });
  std::vector<uint8_t> image;
  if (!teach::fuzz::refused_cleanly([&] { image = serialize_npy(a); })) return 0;
  NpyArray back;
  if (!teach::fuzz::refused_cleanly([&] { back = read_npy(image, "fuzz-again.npy"); }))
    teach::fuzz::invariant_failed("serialize_npy wrote an image that read_npy refuses");
  if (back.dtype != a.dtype || back.item_size != a.item_size || back.shape != a.shape || back.data != a.data)
    teach::fuzz::invariant_failed("npy round trip changed the array");
  return 0;
}
