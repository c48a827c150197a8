// Reader for TensorFlow.js weight files: a model.json whose "weightsManifest" lists groups of
// binary shards ("paths", read in order and concatenated) and the tensors packed in them
// ("weights": name, shape, dtype; raw little-endian values, one after another). Every failure
// (missing or unreadable file, malformed JSON, truncated or oversized shards, unsupported
// dtype or quantization, a missing tensor or one of the wrong shape or dtype) is a one-line
// teach::Error that names the file or tensor.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace teach::text {

class TfjsWeights {
 public:
  // Reads `model_json` and the shards it names (paths relative to its folder).
  static TfjsWeights load(const std::filesystem::path& model_json);

  bool contains(const std::string& name) const { return tensors_.count(name) != 0; }
  size_t size() const { return tensors_.size(); }
  std::vector<std::string> names() const;

  // The tensor `name` (float32 or int32, CPU, contiguous), checked against `shape` and `dtype`;
  // throws teach::Error("<file>: ...") when it is missing or differs.
  const at::Tensor& get(const std::string& name, const std::vector<int64_t>& shape,
                        at::ScalarType dtype) const;
  // A checked scalar constant (shape []), as the graph stores its hyper-parameters.
  double scalar(const std::string& name, at::ScalarType dtype) const;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::map<std::string, at::Tensor> tensors_;
};

}  // namespace teach::text
