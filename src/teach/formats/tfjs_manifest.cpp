#include "teach/formats/tfjs_manifest.h"

#include "teach/core/error.h"

namespace teach::text {
namespace {

// Elements of one tensor, and of one group's shards / 4: far above any real model (USE Lite
// has 7M), low enough that sizes and offsets cannot overflow.
constexpr int64_t kMaxElements = int64_t(1) << 34;

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

}  // namespace

nlohmann::json parse_tfjs_model_json(const std::string& text, const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": invalid JSON: " + one_line(e.what()));
  }
  if (!j.is_object() || !j.contains("weightsManifest") || !j["weightsManifest"].is_array())
    throw Error(where + ": no \"weightsManifest\" array");
  return j;
}

void check_tfjs_group(const nlohmann::json& group, const std::string& gwhere) {
  if (!group.is_object() || !group.contains("paths") || !group["paths"].is_array() || !group.contains("weights") ||
      !group["weights"].is_array())
    throw Error(gwhere + " needs \"paths\" and \"weights\" arrays");
}

std::string tfjs_shard_path(const nlohmann::json& p, const std::string& gwhere) {
  if (!p.is_string()) throw Error(gwhere + ": a path is not a string");
  return p.get<std::string>();
}

std::vector<TfjsTensorSpec> tfjs_group_tensors(const nlohmann::json& group, const std::string& where,
                                               const std::string& gwhere, std::size_t& need) {
  std::vector<TfjsTensorSpec> specs;
  need = 0;
  for (const auto& e : group["weights"]) {
    if (!e.is_object() || !e.contains("name") || !e["name"].is_string() || !e.contains("shape") ||
        !e["shape"].is_array() || !e.contains("dtype") || !e["dtype"].is_string())
      throw Error(gwhere + ": a weight entry needs \"name\", \"shape\" and \"dtype\"");
    TfjsTensorSpec s;
    s.name = e["name"].get<std::string>();
    if (e.contains("quantization")) throw Error(where + ": tensor " + s.name + " is quantized, which is not supported");
    const std::string dt = e["dtype"].get<std::string>();
    if (dt == "float32")
      s.dtype = TfjsDType::float32;
    else if (dt == "int32")
      s.dtype = TfjsDType::int32;
    else
      throw Error(where + ": tensor " + s.name + " has unsupported dtype " + dt);
    int64_t n = 1;
    for (const auto& d : e["shape"]) {
      if (!d.is_number_integer() || d.get<int64_t>() < 0)
        throw Error(where + ": tensor " + s.name + " has an invalid shape");
      s.shape.push_back(d.get<int64_t>());
      if (__builtin_mul_overflow(n, s.shape.back(), &n) || n > kMaxElements)
        throw Error(where + ": tensor " + s.name + " is too large");
    }
    s.offset = need;
    s.nbytes = static_cast<std::size_t>(n) * 4;
    if (__builtin_add_overflow(need, s.nbytes, &need) || need > kMaxElements * 4)
      throw Error(gwhere + ": the tensors are too large");
    specs.push_back(std::move(s));
  }
  return specs;
}

void check_tfjs_shard_bytes(std::size_t have, std::size_t need, const std::string& gwhere) {
  if (have < need)
    throw Error(gwhere + ": shards are truncated: they hold " + std::to_string(have) + " bytes, the manifest needs " +
                std::to_string(need));
  if (have > need)
    throw Error(gwhere + ": shards hold " + std::to_string(have) + " bytes, more than the " + std::to_string(need) +
                " the manifest describes");
}

}  // namespace teach::text
