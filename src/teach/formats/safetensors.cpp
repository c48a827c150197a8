#include "teach/formats/safetensors.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"

namespace teach::formats {
namespace {

constexpr uint64_t kMaxHeader = uint64_t(100) << 20;  // as the reference implementation

struct DTypeInfo {
  DType t;
  std::string_view name;
  size_t size;
};
constexpr DTypeInfo kDTypes[] = {{DType::f64, "F64", 8},     {DType::f32, "F32", 4}, {DType::f16, "F16", 2},
                                 {DType::bf16, "BF16", 2},   {DType::i64, "I64", 8}, {DType::i32, "I32", 4},
                                 {DType::i16, "I16", 2},     {DType::i8, "I8", 1},   {DType::u8, "U8", 1},
                                 {DType::boolean, "BOOL", 1}};

std::string shape_str(const std::vector<int64_t>& s) {
  std::string out = "[";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}

}  // namespace

std::string_view dtype_name(DType t) {
  for (const auto& d : kDTypes)
    if (d.t == t) return d.name;
  return "?";
}

size_t dtype_size(DType t) {
  for (const auto& d : kDTypes)
    if (d.t == t) return d.size;
  return 0;
}

int64_t TensorView::numel() const {
  int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

SafeTensors SafeTensors::open(const std::filesystem::path& path, InputKind kind) {
  auto map = MappedFile::open(path, kind);
  const std::string_view bytes = map->bytes();
  return parse(bytes, path.string(), std::move(map));
}

SafeTensors SafeTensors::parse(std::string_view bytes, const std::string& name, std::shared_ptr<const void> owner) {
  const std::string where = "safetensors file " + name;
  if (bytes.size() < 8) throw Error(where + ": truncated (" + std::to_string(bytes.size()) + " bytes, no header)");
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | uint8_t(bytes[size_t(i)]);
  if (n > kMaxHeader)
    throw Error(where + ": header length " + std::to_string(n) + " exceeds 100 MiB (not a safetensors file?)");
  if (n > bytes.size() - 8)
    throw Error(where + ": truncated (header of " + std::to_string(n) + " bytes, file of " +
                std::to_string(bytes.size()) + ")");
  // The header is a JSON object, padded with spaces at most (the format's rule); a NUL byte would
  // let the JSON parser stop early and accept trailing garbage.
  const std::string_view text = bytes.substr(8, size_t(n));
  if (text.find('\0') != std::string_view::npos)
    throw Error(where + ": the header is not valid JSON (it holds a NUL byte)");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    throw Error(where + ": the header is not valid JSON");
  }
  if (!header.is_object()) throw Error(where + ": the header is not a JSON object");
  SafeTensors st;
  st.name_ = name;
  st.owner_ = std::move(owner);
  const char* data = bytes.data() + 8 + n;
  const uint64_t data_size = bytes.size() - 8 - n;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (const auto& [key, v] : header.items()) {
    if (key == "__metadata__") {
      if (!v.is_object()) throw Error(where + ": __metadata__ is not an object");
      for (const auto& [mk, mv] : v.items()) {
        if (!mv.is_string()) throw Error(where + ": __metadata__." + printable(mk) + " is not a string");
        st.metadata_[mk] = mv.get<std::string>();
      }
      continue;
    }
    const std::string tw = where + ": tensor " + printable(key);
    if (!v.is_object() || !v.contains("dtype") || !v.contains("shape") || !v.contains("data_offsets") || v.size() != 3)
      throw Error(tw + ": expected exactly dtype, shape and data_offsets");
    if (!v["dtype"].is_string()) throw Error(tw + ": dtype is not a string");
    const std::string dt = v["dtype"].get<std::string>();
    const DTypeInfo* info = nullptr;
    for (const auto& d : kDTypes)
      if (d.name == dt) info = &d;
    if (!info) throw Error(tw + ": unsupported dtype '" + printable(dt) + "'");
    TensorView t;
    t.dtype = info->t;
    if (!v["shape"].is_array()) throw Error(tw + ": shape is not an array");
    uint64_t count = 1;
    for (const auto& d : v["shape"]) {
      if (!d.is_number_unsigned()) throw Error(tw + ": shape has a dimension that is not a non-negative integer");
      const uint64_t dim = d.get<uint64_t>();
      if (dim > uint64_t(std::numeric_limits<int64_t>::max()) || (dim && count > data_size / dim))
        throw Error(tw + ": shape " + printable(v["shape"].dump()) + " is larger than the file");
      count *= dim;
      t.shape.push_back(int64_t(dim));
    }
    const auto& off = v["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      throw Error(tw + ": data_offsets must be [begin, end]");
    const uint64_t b = off[0].get<uint64_t>(), e = off[1].get<uint64_t>();
    if (b > e || e > data_size)
      throw Error(tw + ": data_offsets [" + std::to_string(b) + ", " + std::to_string(e) + "] outside the " +
                  std::to_string(data_size) + " data bytes (truncated file?)");
    if (count > (e - b) / info->size || count * info->size != e - b)
      throw Error(tw + ": " + std::string(info->name) + " " + shape_str(t.shape) + " needs " +
                  std::to_string(count * info->size) + " bytes, data_offsets give " + std::to_string(e - b));
    t.nbytes = size_t(e - b);
    const char* p = data + b;
    if (reinterpret_cast<uintptr_t>(p) % info->size) {  // writers need not align; copy those
      auto copy = std::make_unique<char[]>(std::max<size_t>(t.nbytes, 1));
      std::memcpy(copy.get(), p, t.nbytes);
      p = copy.get();
      st.copies_.push_back(std::move(copy));
    }
    t.data = p;
    ranges.push_back({b, e});
    st.tensors_.emplace(key, std::move(t));
  }
  // The data must be covered exactly: no overlaps, no holes, nothing after the last tensor.
  std::sort(ranges.begin(), ranges.end());
  uint64_t at = 0;
  for (const auto& [b, e] : ranges) {
    if (b != at)
      throw Error(where + ": tensor data " + (b < at ? "overlaps" : "has a hole") + " at byte " +
                  std::to_string(std::min(b, at)));
    at = e;
  }
  if (at != data_size)
    throw Error(where + ": " + std::to_string(data_size - at) + " bytes after the last tensor (corrupted file?)");
  return st;
}

const float* SafeTensors::f32(const std::string& tensor, const std::vector<int64_t>& shape) const {
  auto it = tensors_.find(tensor);
  if (it == tensors_.end()) throw Error("safetensors file " + name_ + ": missing tensor " + tensor);
  const TensorView& t = it->second;
  if (t.dtype != DType::f32)
    throw Error("safetensors file " + name_ + ": tensor " + tensor + " is " + std::string(dtype_name(t.dtype)) +
                ", expected F32");
  if (t.shape != shape)
    throw Error("safetensors file " + name_ + ": tensor " + tensor + " has shape " + shape_str(t.shape) +
                ", expected " + shape_str(shape));
  return static_cast<const float*>(t.data);
}

std::string serialize_safetensors(const std::vector<TensorData>& tensors,
                                  const std::map<std::string, std::string>& metadata) {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  uint64_t off = 0;
  for (const auto& t : tensors) {
    if (t.name == "__metadata__" || header.contains(t.name))
      throw Error("safetensors: tensor name '" + t.name + "' used twice");
    uint64_t count = 1;
    for (auto d : t.shape) {
      if (d < 0) throw Error("safetensors: tensor " + t.name + " has a negative dimension");
      count *= uint64_t(d);
    }
    if (count * dtype_size(t.dtype) != t.bytes.size())
      throw Error("safetensors: tensor " + t.name + " has " + std::to_string(t.bytes.size()) + " bytes for shape " +
                  shape_str(t.shape));
    header[t.name] = {
        {"dtype", dtype_name(t.dtype)}, {"shape", t.shape}, {"data_offsets", {off, off + t.bytes.size()}}};
    off += t.bytes.size();
  }
  std::string json = header.dump();
  while ((8 + json.size()) % 8) json += ' ';
  std::string out(8, '\0');
  const uint64_t n = json.size();
  for (int i = 0; i < 8; ++i) out[size_t(i)] = char((n >> (8 * i)) & 0xff);
  out += json;
  out.reserve(out.size() + off);
  for (const auto& t : tensors) out.append(t.bytes.data(), t.bytes.size());
  return out;
}

void write_safetensors(const std::filesystem::path& path, const std::vector<TensorData>& tensors,
                       const std::map<std::string, std::string>& metadata) {
  write_file_atomic(path, serialize_safetensors(tensors, metadata));
}

}  // namespace teach::formats
