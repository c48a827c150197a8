// The header of a checkpoint (out/checkpoint.pt) or a teach 0.1 model file (model.pt): torch archives whose
// records "format" (string), "version" (int) and JSON strings "config" (checkpoint: the
// TrainConfig) or "model_config" + "meta" (model file) say what the archive is before any
// tensor is read. teach_train reads the records with torch and hands them here;
// nothing here needs torch, so the fuzz target of checkpoint headers runs it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "teach/formats/model_config.h"
#include "teach/formats/train_config.h"

namespace teach::train {

inline constexpr const char* kCheckpointFormat = "teach-checkpoint";
inline constexpr const char* kModelFormatV1 = "teach-model";  // model.pt of teach 0.1 (teach-train convert)
inline constexpr int64_t kCheckpointVersion = 1;              // of both kinds

// The records as found: nullopt where the record is absent or of another type.
struct ArchiveHeader {
  std::optional<std::string> format;
  std::optional<int64_t> version;
};

// `what` is "checkpoint" or "model"; `path` names the file in the one-line errors.
void check_archive_header(const ArchiveHeader& h, const char* format, const std::string& what, const std::string& path);
// The checkpoint's "config" record, parsed and validated (invalid JSON is a one-line error).
TrainConfig checkpoint_config(const std::optional<std::string>& config_json, const std::string& path);
// The model file's "model_config" record, parsed and validated.
model::ModelConfig model_file_config(const std::optional<std::string>& config_json, const std::string& path);
// The model file's "meta" record (provenance, feature statistics), parsed.
nlohmann::json model_file_meta(const std::string& meta_json, const std::string& path);

}  // namespace teach::train
