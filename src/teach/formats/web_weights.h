// Weights for the web (teach web-export, the WebAssembly build in src/wasm): the shipped model
// and USE-Lite as files a static site serves, smaller than float32, and their way back to the
// float32 files the core's readers take. Three precisions:
// - f32: as shipped (joints equal native to ~1e-5 m; 34 MB with the model's motion encoder gone);
// - compact (the default, ~24 MB in all): the model in float32; USE-Lite's embedding table as
//   uint16 per row (each row's min and step in float32: abs. error <= step / 2), its other
//   float32 tensors as "float24" (float32 rounded to nearest even at 15 of its 23 mantissa bits,
//   the three high bytes stored; rel. error <= 2^-16). Joints within 2e-4 m of native on the test
//   sequences;
// - f16: everything IEEE float16 (16 MB; joints off by up to ~1e-2 m: below the 1e-3 m bound
//   the site promises, so not the default).
// The model is a safetensors file (F16 tensors for f16; metadata unchanged) without its motion
// encoder (training only). USE-Lite's model.json is reduced to its "weightsManifest" with ONE
// group whose only path is "weights.bin"; a packed tensor says how in "quantization": tfjs's own
// {"dtype": "float16"}, or teach's {"dtype": "float24"} and {"dtype": "uint16_rows", "rows": R}
// (R x 2 float32 min/step, then the uint16 values). unpack_tfjs writes the float32 group back
// ("weights.f32.bin") for text::TfjsWeights. float16 rounds to nearest even; values beyond its
// range become +-inf (none in these models).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace teach::formats {

enum class WebPrecision { f16, compact, f32 };
WebPrecision parse_precision(const std::string& s);  // "f16" | "compact" | "f32"; a one-line error otherwise
const char* to_string(WebPrecision p);

uint16_t float_to_half(float f);
float half_to_float(uint16_t h);
// float24: the three high bytes of f rounded to nearest even at 15 mantissa bits.
uint32_t float_to_f24(float f);  // in the low 24 bits
float f24_to_float(uint32_t b);

// The model file's bytes for generation (no motion encoder) with its F32 tensors in `p`.
std::string pack_model(const std::filesystem::path& model_file, WebPrecision p);
// A packed model's bytes (F16 or F32) as the F32 file read_model_file takes.
std::string unpack_model(std::string_view bytes, const std::string& name);

struct TfjsFiles {
  std::string model_json;  // the manifest
  std::string weights;     // the group's bytes
};
// USE-Lite's dist/model.json (and the shards it names) packed in `p`.
TfjsFiles pack_tfjs(const std::filesystem::path& model_json, WebPrecision p);
// Packed files back to float32: the manifest names "weights.f32.bin".
TfjsFiles unpack_tfjs(const std::string& model_json, std::string_view weights, const std::string& where);

}  // namespace teach::formats
