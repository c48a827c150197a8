#include "teach/text/tfjs_weights.h"

#include <torch/torch.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "teach/core/error.h"

namespace teach::text {
namespace {

static_assert(std::endian::native == std::endian::little, "tfjs shards are little-endian");

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

std::string shape_str(at::IntArrayRef shape) {
  std::ostringstream os;
  os << "[";
  for (size_t i = 0; i < shape.size(); ++i) os << (i ? ", " : "") << shape[i];
  os << "]";
  return os.str();
}

std::string dtype_name(at::ScalarType t) {
  if (t == at::kFloat) return "float32";
  if (t == at::kInt) return "int32";
  return std::string(c10::toString(t));
}

std::string read_all(const std::filesystem::path& p, const std::string& what) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw Error(what + " " + p.string() + ": cannot open");
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw Error(what + " " + p.string() + ": read error");
  return ss.str();
}

}  // namespace

TfjsWeights TfjsWeights::load(const std::filesystem::path& model_json) {
  TfjsWeights w;
  w.path_ = model_json;
  const std::string where = model_json.string();
  const std::string text = read_all(model_json, "tfjs model");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": invalid JSON: " + one_line(e.what()));
  }
  if (!j.is_object() || !j.contains("weightsManifest") || !j["weightsManifest"].is_array())
    throw Error(where + ": no \"weightsManifest\" array");
  const auto dir = model_json.parent_path();
  size_t gi = 0;
  for (const auto& group : j["weightsManifest"]) {
    const std::string gwhere = where + ": weightsManifest[" + std::to_string(gi) + "]";
    if (!group.is_object() || !group.contains("paths") || !group["paths"].is_array() ||
        !group.contains("weights") || !group["weights"].is_array())
      throw Error(gwhere + " needs \"paths\" and \"weights\" arrays");
    std::string bytes;
    for (const auto& p : group["paths"]) {
      if (!p.is_string()) throw Error(gwhere + ": a path is not a string");
      bytes += read_all(dir / p.get<std::string>(), "tfjs weight shard");
    }
    // First pass: the manifest's byte count, so a short shard is reported as such.
    struct Spec {
      std::string name;
      std::vector<int64_t> shape;
      at::ScalarType dtype;
      size_t offset, nbytes;
    };
    std::vector<Spec> specs;
    size_t need = 0;
    for (const auto& e : group["weights"]) {
      if (!e.is_object() || !e.contains("name") || !e["name"].is_string() || !e.contains("shape") ||
          !e["shape"].is_array() || !e.contains("dtype") || !e["dtype"].is_string())
        throw Error(gwhere + ": a weight entry needs \"name\", \"shape\" and \"dtype\"");
      Spec s;
      s.name = e["name"].get<std::string>();
      if (e.contains("quantization"))
        throw Error(where + ": tensor " + s.name + " is quantized, which is not supported");
      const std::string dt = e["dtype"].get<std::string>();
      if (dt == "float32") s.dtype = at::kFloat;
      else if (dt == "int32") s.dtype = at::kInt;
      else throw Error(where + ": tensor " + s.name + " has unsupported dtype " + dt);
      int64_t n = 1;
      for (const auto& d : e["shape"]) {
        if (!d.is_number_integer() || d.get<int64_t>() < 0)
          throw Error(where + ": tensor " + s.name + " has an invalid shape");
        s.shape.push_back(d.get<int64_t>());
        n *= s.shape.back();
      }
      s.offset = need;
      s.nbytes = static_cast<size_t>(n) * 4;
      need += s.nbytes;
      specs.push_back(std::move(s));
    }
    if (bytes.size() < need)
      throw Error(gwhere + ": shards are truncated: they hold " + std::to_string(bytes.size()) +
                  " bytes, the manifest needs " + std::to_string(need));
    if (bytes.size() > need)
      throw Error(gwhere + ": shards hold " + std::to_string(bytes.size()) +
                  " bytes, more than the " + std::to_string(need) + " the manifest describes");
    for (const auto& s : specs) {
      at::Tensor t = torch::empty(s.shape, torch::TensorOptions().dtype(s.dtype));
      if (s.nbytes) std::memcpy(t.data_ptr(), bytes.data() + s.offset, s.nbytes);
      if (!w.tensors_.emplace(s.name, t).second) throw Error(where + ": tensor " + s.name + " is listed twice");
    }
    ++gi;
  }
  return w;
}

std::vector<std::string> TfjsWeights::names() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : tensors_) out.push_back(k);
  return out;
}

const at::Tensor& TfjsWeights::get(const std::string& name, const std::vector<int64_t>& shape,
                                   at::ScalarType dtype) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end()) throw Error(path_.string() + ": missing tensor " + name);
  const at::Tensor& t = it->second;
  if (t.sizes() != at::IntArrayRef(shape))
    throw Error(path_.string() + ": tensor " + name + " has shape " + shape_str(t.sizes()) + ", expected " +
                shape_str(shape));
  if (t.scalar_type() != dtype)
    throw Error(path_.string() + ": tensor " + name + " has dtype " + dtype_name(t.scalar_type()) +
                ", expected " + dtype_name(dtype));
  return t;
}

double TfjsWeights::scalar(const std::string& name, at::ScalarType dtype) const {
  return get(name, {}, dtype).item<double>();
}

}  // namespace teach::text
