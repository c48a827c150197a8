// TeachModel <-> the teach model file (teach/formats/model_file.h): parameters under their
// released names as float32 (buffers such as the positional tables are not stored).
#pragma once

#include <filesystem>

#include "teach/formats/model_file.h"
#include "teach_train/model/teach_model.h"

namespace teach::model {

void save_model_file(const std::filesystem::path& path, TeachModel& m, const formats::ModelMeta& meta);
// The model and its metadata; every parameter must be in the file with its shape (tensors the
// model does not have are an error too, so a file for another config is refused).
TeachModel load_model_file(const std::filesystem::path& path, formats::ModelMeta* meta = nullptr);

}  // namespace teach::model
