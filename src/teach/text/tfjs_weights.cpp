#include "teach/text/tfjs_weights.h"

#include <torch/torch.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "teach/core/error.h"
#include "teach/formats/tfjs_manifest.h"

namespace teach::text {
namespace {

static_assert(std::endian::native == std::endian::little, "tfjs shards are little-endian");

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
  const nlohmann::json j = parse_tfjs_model_json(read_all(model_json, "tfjs model"), where);
  const auto dir = model_json.parent_path();
  size_t gi = 0;
  for (const auto& group : j["weightsManifest"]) {
    const std::string gwhere = where + ": weightsManifest[" + std::to_string(gi) + "]";
    check_tfjs_group(group, gwhere);
    std::string bytes;
    for (const auto& p : group["paths"]) bytes += read_all(dir / tfjs_shard_path(p, gwhere), "tfjs weight shard");
    // The manifest's byte count first, so a short shard is reported as such.
    size_t need = 0;
    const auto specs = tfjs_group_tensors(group, where, gwhere, need);
    check_tfjs_shard_bytes(bytes.size(), need, gwhere);
    for (const auto& s : specs) {
      const at::ScalarType dtype = s.dtype == TfjsDType::int32 ? at::kInt : at::kFloat;
      at::Tensor t = torch::empty(s.shape, torch::TensorOptions().dtype(dtype));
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
