// Reader for TensorFlow.js weight files: a model.json whose "weightsManifest" lists groups of
// binary shards ("paths", read in order and concatenated) and the tensors packed in them
// ("weights": name, shape, dtype; raw little-endian values, one after another). The shards are
// mapped back to back (MappedFile::open_concatenated), so tensors are used in place. Every
// failure (missing or unreadable file, malformed JSON, truncated or oversized shards,
// unsupported dtype or quantization, a missing tensor or one of the wrong shape or dtype) is a
// one-line teach::Error that names the file or tensor.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "teach/core/mapped_file.h"
#include "teach/formats/tfjs_manifest.h"

namespace teach::text {

class TfjsWeights {
 public:
  // Reads `model_json` and maps the shards it names (paths relative to its folder).
  static TfjsWeights load(const std::filesystem::path& model_json);

  bool contains(const std::string& name) const { return tensors_.count(name) != 0; }
  size_t size() const { return tensors_.size(); }
  std::vector<std::string> names() const;

  // The float32 tensor `name`, checked against `shape`; throws "<file>: ..." when it is missing
  // or differs. The pointer lives as long as this object (or a copy of it).
  const float* f32(const std::string& name, const std::vector<int64_t>& shape) const;
  const int32_t* i32(const std::string& name, const std::vector<int64_t>& shape) const;
  // A checked scalar constant (shape []), as the graph stores its hyper-parameters.
  double scalar(const std::string& name, TfjsDType dtype) const;

  const std::filesystem::path& path() const { return path_; }

 private:
  struct Entry {
    TfjsTensorSpec spec;
    const char* data;
  };
  const Entry& get(const std::string& name, const std::vector<int64_t>& shape, TfjsDType dtype) const;
  std::filesystem::path path_;
  std::vector<std::shared_ptr<const MappedFile>> shards_;  // one per manifest group
  std::map<std::string, Entry> tensors_;
};

}  // namespace teach::text
