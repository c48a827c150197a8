#include "teach/text/tfjs_weights.h"

#include <bit>
#include <cstring>
#include <sstream>

#include <nlohmann/json.hpp>

#include "teach/core/error.h"
#include "teach/core/input_file.h"

namespace teach::text {
namespace {

static_assert(std::endian::native == std::endian::little, "tfjs shards are little-endian");

std::string shape_str(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

const char* dtype_name(TfjsDType t) { return t == TfjsDType::int32 ? "int32" : "float32"; }

}  // namespace

TfjsWeights TfjsWeights::load(const std::filesystem::path& model_json) {
  TfjsWeights w;
  w.path_ = model_json;
  const std::string where = model_json.string();
  const nlohmann::json j = parse_tfjs_model_json(read_input(model_json, InputKind::text_encoder), where);
  const auto dir = model_json.parent_path();
  size_t gi = 0;
  for (const auto& group : j["weightsManifest"]) {
    const std::string gwhere = where + ": weightsManifest[" + std::to_string(gi) + "]";
    check_tfjs_group(group, gwhere);
    std::vector<std::filesystem::path> paths;
    for (const auto& p : group["paths"]) paths.push_back(dir / tfjs_shard_path(p, gwhere));
    // The manifest's byte count first, so a short shard is reported as such.
    size_t need = 0;
    const auto specs = tfjs_group_tensors(group, where, gwhere, need);
    auto shards = MappedFile::open_concatenated(paths, InputKind::weight_shard,
                                                [&](size_t total) { check_tfjs_shard_bytes(total, need, gwhere); });
    for (const auto& s : specs) {
      if (s.offset % 4) throw Error(gwhere + ": tensor " + s.name + " is not 4-byte aligned in its shards");
      if (!w.tensors_.emplace(s.name, Entry{s, shards->data() + s.offset}).second)
        throw Error(where + ": tensor " + s.name + " is listed twice");
    }
    w.shards_.push_back(std::move(shards));
    ++gi;
  }
  return w;
}

std::vector<std::string> TfjsWeights::names() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : tensors_) out.push_back(k);
  return out;
}

const TfjsWeights::Entry& TfjsWeights::get(const std::string& name, const std::vector<int64_t>& shape,
                                           TfjsDType dtype) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end()) throw Error(path_.string() + ": missing tensor " + name);
  const auto& s = it->second.spec;
  if (s.shape != shape)
    throw Error(path_.string() + ": tensor " + name + " has shape " + shape_str(s.shape) + ", expected " +
                shape_str(shape));
  if (s.dtype != dtype)
    throw Error(path_.string() + ": tensor " + name + " has dtype " + dtype_name(s.dtype) + ", expected " +
                dtype_name(dtype));
  return it->second;
}

const float* TfjsWeights::f32(const std::string& name, const std::vector<int64_t>& shape) const {
  return reinterpret_cast<const float*>(get(name, shape, TfjsDType::float32).data);
}

const int32_t* TfjsWeights::i32(const std::string& name, const std::vector<int64_t>& shape) const {
  return reinterpret_cast<const int32_t*>(get(name, shape, TfjsDType::int32).data);
}

double TfjsWeights::scalar(const std::string& name, TfjsDType dtype) const {
  const char* p = get(name, {}, dtype).data;
  if (dtype == TfjsDType::int32) {
    int32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }
  float v;
  std::memcpy(&v, p, 4);
  return v;
}

}  // namespace teach::text
