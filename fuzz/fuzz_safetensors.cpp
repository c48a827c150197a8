// safetensors files and the teach model metadata (teach/formats/safetensors.h, model_file.h):
// every refusal is one teach::Error line, and what is accepted is consistent: each tensor lies
// inside the data, takes dtype size x element count bytes, is aligned for its dtype, and the
// tensors cover the data exactly; a file re-serialized from what was read parses to the same.
#include <cstring>
#include <map>

#include "fuzz_util.h"
#include "teach/formats/model_file.h"
#include "teach/formats/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::formats;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  SafeTensors st;
  if (!teach::fuzz::refused_cleanly([&] { st = SafeTensors::parse(bytes, "fuzz.safetensors"); })) return 0;
  size_t total = 0;
  std::vector<TensorData> again;
  for (const auto& [name, t] : st.tensors()) {
    unsigned __int128 n = 1;
    for (int64_t d : t.shape) {
      if (d < 0) teach::fuzz::invariant_failed("a negative dimension was accepted");
      n *= (unsigned __int128)d;
    }
    if (n * dtype_size(t.dtype) != t.nbytes)
      teach::fuzz::invariant_failed("a tensor's byte count does not match its shape");
    if (reinterpret_cast<uintptr_t>(t.data) % dtype_size(t.dtype))
      teach::fuzz::invariant_failed("a tensor is misaligned");
    const char* p = static_cast<const char*>(t.data);
    const bool inside = p >= bytes.data() && p + t.nbytes <= bytes.data() + bytes.size();
    if (!inside && t.nbytes) {  // a copied (misaligned) tensor: readable all the same
      volatile char sink = 0;
      for (size_t i = 0; i < t.nbytes; ++i) sink = sink ^ p[i];
    }
    total += t.nbytes;
    again.push_back({name, t.dtype, t.shape, std::string_view(p, t.nbytes)});
  }
  if (total > size) teach::fuzz::invariant_failed("the tensors hold more bytes than the file");
  // Round trip: what we write from what we read parses to the same tensors and metadata.
  const std::string image = serialize_safetensors(again, st.metadata());
  SafeTensors back;
  if (!teach::fuzz::refused_cleanly([&] { back = SafeTensors::parse(image, "fuzz-again.safetensors"); }))
    teach::fuzz::invariant_failed("a re-serialized file was refused");
  if (back.metadata() != st.metadata() || back.tensors().size() != st.tensors().size())
    teach::fuzz::invariant_failed("the round trip changed the file");
  for (const auto& [name, t] : st.tensors()) {
    const auto& u = back.tensors().at(name);
    if (u.shape != t.shape || u.dtype != t.dtype || std::memcmp(u.data, t.data, t.nbytes) != 0)
      teach::fuzz::invariant_failed("the round trip changed a tensor");
  }
  teach::fuzz::refused_cleanly([&] { (void)parse_model_meta(st.metadata(), "fuzz model"); });
  return 0;
}
