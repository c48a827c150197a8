#include "teach_train/train/checkpoint_header.h"

#include "teach/core/error.h"

namespace teach::train {
namespace {

nlohmann::json parse_record(const std::string& text, const std::string& where) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    throw Error(where + " is not valid JSON");
  }
}

}  // namespace

void check_archive_header(const ArchiveHeader& h, const char* format, const std::string& what,
                          const std::string& path) {
  if (!h.format || *h.format != format) throw Error(what + " " + path + ": not a teach " + what + " file");
  if (!h.version || *h.version != kCheckpointVersion) throw Error(what + " " + path + ": unsupported version");
}

TrainConfig checkpoint_config(const std::optional<std::string>& config_json, const std::string& path) {
  if (!config_json) throw Error("checkpoint " + path + ": no config");
  return TrainConfig::from_json(parse_record(*config_json, "checkpoint " + path + ": its config"));
}

model::ModelConfig model_file_config(const std::optional<std::string>& config_json, const std::string& path) {
  if (!config_json) throw Error("model " + path + ": no model config");
  return model::ModelConfig::from_json(parse_record(*config_json, "model " + path + ": its model config"));
}

nlohmann::json model_file_meta(const std::string& meta_json, const std::string& path) {
  return parse_record(meta_json, "model " + path + ": its meta record");
}

}  // namespace teach::train
