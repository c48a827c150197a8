// The torch-free half of the TensorFlow.js weight reader (teach/text/tfjs_weights.h): parsing
// and validating model.json's "weightsManifest" (groups of shard paths and the tensors packed
// in them) and the shard byte counts. TfjsWeights::load calls these in order and only adds the
// file reads and the tensors; the fuzz target calls them on arbitrary text.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace teach::text {

enum class TfjsDType { float32, int32 };

struct TfjsTensorSpec {
  std::string name;
  std::vector<int64_t> shape;
  TfjsDType dtype = TfjsDType::float32;
  std::size_t offset = 0;  // into the group's concatenated shards
  std::size_t nbytes = 0;
};

// Parses model.json's text (`where` names the file in errors) and checks it is an object with
// a "weightsManifest" array.
nlohmann::json parse_tfjs_model_json(const std::string& text, const std::string& where);
// A manifest group needs "paths" and "weights" arrays; `gwhere` is "<file>: weightsManifest[i]".
void check_tfjs_group(const nlohmann::json& group, const std::string& gwhere);
// One entry of "paths": a string, the shard's path relative to model.json's folder.
std::string tfjs_shard_path(const nlohmann::json& path, const std::string& gwhere);
// The tensors of a group, packed one after another in shard order; `need` receives the bytes
// they take. Refuses quantized tensors, dtypes other than float32/int32, negative or
// non-integer dimensions and tensors (or groups) over 2^34 elements, so no size overflows.
std::vector<TfjsTensorSpec> tfjs_group_tensors(const nlohmann::json& group, const std::string& where,
                                               const std::string& gwhere, std::size_t& need);
// The group's shards must hold exactly `need` bytes.
void check_tfjs_shard_bytes(std::size_t have, std::size_t need, const std::string& gwhere);

}  // namespace teach::text
