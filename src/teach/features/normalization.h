// Per-dimension normalization of the 135-D features: (f - mean) / (std + 1e-12) (SPEC §2.6).
#pragma once

#include <ATen/core/Tensor.h>

#include <filesystem>
#include <vector>

namespace teach::features {

class Normalizer {
 public:
  Normalizer() = default;
  Normalizer(at::Tensor mean, at::Tensor std);  // (135,) each

  // The TSV of the released statistics: '#' comment lines, a header "idx name mean std",
  // 135 rows whose names must equal feature_names().
  static Normalizer load_tsv(const std::filesystem::path& path);
  void save_tsv(const std::filesystem::path& path, const std::string& comment = "") const;

  // Mean and (unbiased) standard deviation over every frame of every clip (T_i, 135).
  static Normalizer compute(const std::vector<at::Tensor>& clips);

  at::Tensor normalize(const at::Tensor& f) const;
  at::Tensor unnormalize(const at::Tensor& f) const;

  const at::Tensor& mean() const { return mean_; }
  const at::Tensor& std() const { return std_; }
  bool defined() const { return mean_.defined(); }

 private:
  at::Tensor mean_, std_;  // float64, (135,)
};

}  // namespace teach::features
