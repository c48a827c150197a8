#include "teach/formats/web_weights.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/core/mapped_file.h"
#include "teach/formats/safetensors.h"
#include "teach/formats/tfjs_manifest.h"

namespace teach::formats {
namespace {

static_assert(std::endian::native == std::endian::little, "weights are little-endian");

// std::bit_cast, which emscripten 3.1.6's libc++ lacks.
template <class To, class From>
To bits(From f) {
  static_assert(sizeof(To) == sizeof(From));
  To t;
  std::memcpy(&t, &f, sizeof t);
  return t;
}

std::string halves(const float* x, size_t n) {
  std::string out(n * 2, '\0');
  for (size_t i = 0; i < n; ++i) {
    const uint16_t h = float_to_half(x[i]);
    std::memcpy(out.data() + 2 * i, &h, 2);
  }
  return out;
}

std::string widen(const char* p, size_t n) {
  std::string out(n * 4, '\0');
  for (size_t i = 0; i < n; ++i) {
    uint16_t h;
    std::memcpy(&h, p + 2 * i, 2);
    const float f = half_to_float(h);
    std::memcpy(out.data() + 4 * i, &f, 4);
  }
  return out;
}

// USE-Lite's embedding table: uint16 per row in the compact precision.
const std::string kEmbeddingTable = "module/Embeddings_en";

}  // namespace

WebPrecision parse_precision(const std::string& s) {
  if (s == "f16") return WebPrecision::f16;
  if (s == "compact") return WebPrecision::compact;
  if (s == "f32") return WebPrecision::f32;
  throw Error("web weights: unknown precision '" + printable(s) + "' (f16, compact or f32)");
}

const char* to_string(WebPrecision p) {
  return p == WebPrecision::f16 ? "f16" : p == WebPrecision::compact ? "compact" : "f32";
}

uint32_t float_to_f24(float f) {
  const uint32_t x = bits<uint32_t>(f);
  if ((x & 0x7f800000u) == 0x7f800000u) return (x >> 8) | ((x & 0xffu) && !(x & 0x7fff00u) ? 1u : 0u);  // inf, nan
  const uint32_t r = x + 0x7fu + ((x >> 8) & 1u);  // nearest even; a carry into the exponent is right
  return r >> 8;
}

float f24_to_float(uint32_t b) { return bits<float>(b << 8); }

uint16_t float_to_half(float f) {
  const uint32_t x = bits<uint32_t>(f);
  const uint16_t sign = uint16_t((x >> 16) & 0x8000);
  const uint32_t ax = x & 0x7fffffffu;
  if (ax >= 0x7f800000u) return uint16_t(sign | 0x7c00 | (ax > 0x7f800000u ? 0x200 : 0));  // inf, nan
  if (ax >= 0x477ff000u) return uint16_t(sign | 0x7c00);                                   // rounds beyond 65504: inf
  if (ax < 0x38800000u) {  // below 2^-14: a subnormal half (or 0)
    // value = ax as float; half subnormal unit = 2^-24: round(value * 2^24) to nearest even.
    const float v = bits<float>(ax) * 16777216.0f;  // exact: a power-of-two scaling
    const float r = v - float(int32_t(v));
    int32_t q = int32_t(v);
    if (r > 0.5f || (r == 0.5f && (q & 1))) ++q;
    return uint16_t(sign | q);
  }
  // Normal: rebias the exponent, round the 13 dropped mantissa bits to nearest even.
  const uint32_t m = ax + 0xc8000000u;  // exponent - 112 (127 - 15), in place
  const uint32_t lsb = (m >> 13) & 1;
  return uint16_t(sign | ((m + 0x0fffu + lsb) >> 13));
}

float half_to_float(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000) << 16, e = (h >> 10) & 0x1f, m = h & 0x3ff;
  if (e == 0) {  // zero or subnormal: m * 2^-24
    const float v = float(m) * (1.0f / 16777216.0f);
    return bits<float>(bits<uint32_t>(v) | sign);
  }
  if (e == 31) return bits<float>(sign | 0x7f800000u | (m << 13));
  return bits<float>(sign | ((e + 112) << 23) | (m << 13));
}

std::string pack_model(const std::filesystem::path& model_file, WebPrecision p) {
  const auto st = formats::SafeTensors::open(model_file);
  std::vector<std::string> store;
  store.reserve(st.tensors().size());
  std::vector<formats::TensorData> out;
  for (const auto& [name, t] : st.tensors()) {
    if (name.rfind("motionencoder.", 0) == 0) continue;  // training only
    formats::TensorData d{name, t.dtype, t.shape, {static_cast<const char*>(t.data), t.nbytes}};
    if (t.dtype == formats::DType::f32 && p == WebPrecision::f16) {
      store.push_back(halves(static_cast<const float*>(t.data), size_t(t.numel())));
      d.dtype = formats::DType::f16;
      d.bytes = store.back();
    }
    out.push_back(d);
  }
  return formats::serialize_safetensors(out, st.metadata());
}

std::string unpack_model(std::string_view bytes, const std::string& name) {
  const auto st = formats::SafeTensors::parse(bytes, name);
  std::vector<std::string> store;
  store.reserve(st.tensors().size());
  std::vector<formats::TensorData> out;
  for (const auto& [tname, t] : st.tensors()) {
    formats::TensorData d{tname, t.dtype, t.shape, {static_cast<const char*>(t.data), t.nbytes}};
    if (t.dtype == formats::DType::f16) {
      store.push_back(widen(static_cast<const char*>(t.data), size_t(t.numel())));
      d.dtype = formats::DType::f32;
      d.bytes = store.back();
    }
    out.push_back(d);
  }
  return formats::serialize_safetensors(out, st.metadata());
}

TfjsFiles pack_tfjs(const std::filesystem::path& model_json, WebPrecision p) {
  const std::string where = model_json.string();
  const auto j = text::parse_tfjs_model_json(read_input(model_json, InputKind::text_encoder), where);
  nlohmann::json weights = nlohmann::json::array();
  TfjsFiles out;
  size_t gi = 0;
  for (const auto& group : j["weightsManifest"]) {
    const std::string gwhere = where + ": weightsManifest[" + std::to_string(gi++) + "]";
    text::check_tfjs_group(group, gwhere);
    std::vector<std::filesystem::path> paths;
    for (const auto& path : group["paths"])
      paths.push_back(model_json.parent_path() / text::tfjs_shard_path(path, gwhere));
    size_t need = 0;
    const auto specs = text::tfjs_group_tensors(group, where, gwhere, need);
    const auto shards = MappedFile::open_concatenated(
        paths, InputKind::weight_shard, [&](size_t total) { text::check_tfjs_shard_bytes(total, need, gwhere); });
    for (size_t i = 0; i < specs.size(); ++i) {
      const auto& s = specs[i];
      nlohmann::json e = group["weights"][i];
      const char* data = shards->data() + s.offset;
      const size_t n = s.nbytes / 4;
      std::vector<float> x(s.dtype == text::TfjsDType::float32 ? n : 0);
      if (!x.empty()) std::memcpy(x.data(), data, s.nbytes);
      if (!x.empty() && p == WebPrecision::f16) {
        out.weights += halves(x.data(), n);
        e["quantization"] = {{"dtype", "float16"}};
      } else if (!x.empty() && p == WebPrecision::compact && s.name == kEmbeddingTable && s.shape.size() == 2 &&
                 s.shape[0] > 0 && s.shape[1] > 0) {
        const size_t rows = size_t(s.shape[0]), cols = size_t(s.shape[1]);
        std::vector<float> lo_step(2 * rows);
        std::string q(n * 2, '\0');
        for (size_t r = 0; r < rows; ++r) {
          const float* row = x.data() + r * cols;
          float lo = row[0], hi = row[0];
          for (size_t c = 0; c < cols; ++c) lo = std::min(lo, row[c]), hi = std::max(hi, row[c]);
          const float step = hi > lo ? (hi - lo) / 65535.0f : 1.0f;
          lo_step[2 * r] = lo, lo_step[2 * r + 1] = step;
          for (size_t c = 0; c < cols; ++c) {
            const uint16_t v = uint16_t(std::lround(std::clamp((row[c] - lo) / step, 0.0f, 65535.0f)));
            std::memcpy(q.data() + 2 * (r * cols + c), &v, 2);
          }
        }
        out.weights.append(reinterpret_cast<const char*>(lo_step.data()), lo_step.size() * 4);
        out.weights += q;
        e["quantization"] = {{"dtype", "uint16_rows"}, {"rows", rows}};
      } else if (!x.empty() && p == WebPrecision::compact) {
        std::string b(n * 3, '\0');
        for (size_t k = 0; k < n; ++k) {
          const uint32_t v = float_to_f24(x[k]);
          b[3 * k] = char(v & 0xff), b[3 * k + 1] = char((v >> 8) & 0xff), b[3 * k + 2] = char((v >> 16) & 0xff);
        }
        out.weights += b;
        e["quantization"] = {{"dtype", "float24"}};
      } else {
        out.weights.append(data, s.nbytes);
      }
      weights.push_back(e);
    }
  }
  nlohmann::json m = {{"format", "teach-web-tfjs"},
                      {"weightsManifest", nlohmann::json::array({{{"paths", {"weights.bin"}}, {"weights", weights}}})}};
  out.model_json = m.dump();
  return out;
}

TfjsFiles unpack_tfjs(const std::string& model_json, std::string_view bytes, const std::string& where) {
  auto j = text::parse_tfjs_model_json(model_json, where);
  if (j["weightsManifest"].size() != 1) throw Error(where + ": expected one weight group");
  auto& group = j["weightsManifest"][0];
  text::check_tfjs_group(group, where + ": weightsManifest[0]");
  TfjsFiles out;
  size_t at = 0;
  for (auto& e : group["weights"]) {
    std::string how;  // "", "float16", "float24", "uint16_rows"
    size_t rows = 0;
    if (e.is_object() && e.contains("quantization")) {
      const auto& q = e["quantization"];
      if (q.is_object() && q.contains("dtype") && q["dtype"].is_string()) how = q["dtype"].get<std::string>();
      if ((how != "float16" && how != "float24" && how != "uint16_rows") || e.value("dtype", "") != "float32")
        throw Error(where + ": unsupported quantization (float32 tensors as float16, float24 or uint16_rows)");
      if (how == "uint16_rows") {
        if (!q.contains("rows") || !q["rows"].is_number_unsigned() || q["rows"].get<size_t>() == 0)
          throw Error(where + ": uint16_rows needs \"rows\"");
        rows = q["rows"].get<size_t>();
      }
      e.erase("quantization");
    }
    // The rest of the entry is checked as an unquantized one.
    nlohmann::json one = {{"paths", nlohmann::json::array()}, {"weights", nlohmann::json::array({e})}};
    size_t n4 = 0;
    text::tfjs_group_tensors(one, where, where, n4);
    const size_t count = n4 / 4;
    if (how == "uint16_rows" && count % rows) throw Error(where + ": uint16_rows: rows do not divide the tensor");
    const size_t n = how == "float16"       ? 2 * count
                     : how == "float24"     ? 3 * count
                     : how == "uint16_rows" ? 8 * rows + 2 * count
                                            : n4;
    if (n > bytes.size() - at) throw Error(where + ": weights.bin is truncated");
    const char* p = bytes.data() + at;
    if (how == "float16") {
      out.weights += widen(p, count);
    } else if (how == "float24") {
      std::string w(n4, '\0');
      for (size_t k = 0; k < count; ++k) {
        const uint32_t b =
            uint32_t(uint8_t(p[3 * k])) | uint32_t(uint8_t(p[3 * k + 1])) << 8 | uint32_t(uint8_t(p[3 * k + 2])) << 16;
        const float f = f24_to_float(b);
        std::memcpy(w.data() + 4 * k, &f, 4);
      }
      out.weights += w;
    } else if (how == "uint16_rows") {
      const size_t cols = count / rows;
      std::string w(n4, '\0');
      for (size_t r = 0; r < rows; ++r) {
        float lo, step;
        std::memcpy(&lo, p + 8 * r, 4);
        std::memcpy(&step, p + 8 * r + 4, 4);
        for (size_t c = 0; c < cols; ++c) {
          uint16_t v;
          std::memcpy(&v, p + 8 * rows + 2 * (r * cols + c), 2);
          const float f = lo + float(v) * step;
          std::memcpy(w.data() + 4 * (r * cols + c), &f, 4);
        }
      }
      out.weights += w;
    } else {
      out.weights.append(p, n);
    }
    at += n;
  }
  if (at != bytes.size()) throw Error(where + ": weights.bin holds more bytes than the manifest describes");
  group["paths"] = {"weights.f32.bin"};
  out.model_json = j.dump();
  return out;
}

}  // namespace teach::formats
