#include "teach_train/model/model_io.h"

#include <torch/torch.h>

#include <set>

#include "teach/core/error.h"

namespace teach::model {

void save_model_file(const std::filesystem::path& path, TeachModel& m, const formats::ModelMeta& meta) {
  std::vector<at::Tensor> keep;  // contiguous float32 CPU copies the views below point into
  std::vector<formats::TensorData> tensors;
  for (const auto& p : m->named_parameters()) {
    keep.push_back(p.value().detach().to(torch::kCPU, torch::kFloat32).contiguous());
    const auto& t = keep.back();
    tensors.push_back({p.key(), formats::DType::f32, t.sizes().vec(),
                       std::string_view(static_cast<const char*>(t.data_ptr()), size_t(t.numel()) * 4)});
  }
  formats::write_model_file(path, meta, tensors);
}

TeachModel load_model_file(const std::filesystem::path& path, formats::ModelMeta* meta) {
  auto file = formats::read_model_file(path);
  TeachModel m(file.meta.config);
  const std::string where = "model " + path.string();
  std::set<std::string> used;
  torch::NoGradGuard no_grad;
  for (auto& p : m->named_parameters()) {
    const auto shape = p.value().sizes().vec();
    const float* data = file.tensors.f32(p.key(), shape);
    p.value().copy_(torch::from_blob(const_cast<float*>(data), shape, torch::kFloat32));
    used.insert(p.key());
  }
  // The vocabulary's embeddings are no parameter: they come back in meta.
  for (const auto& [name, t] : file.tensors.tensors())
    if (!used.count(name) && name != formats::kVocabularyTensor)
      throw Error(where + ": tensor " + name + " is not a parameter of its model config");
  m->eval();
  if (meta) *meta = std::move(file.meta);
  return m;
}

}  // namespace teach::model
