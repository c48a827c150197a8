// Per-dimension normalization of the 135-D features: (f - mean) / (std + 1e-12) (DEFINITIONS §2.6).
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace teach::features {

class Normalizer {
 public:
  Normalizer() = default;
  Normalizer(std::vector<double> mean, std::vector<double> std);  // 135 each

  // The TSV of the released statistics: '#' comment lines, a header "idx name mean std",
  // 135 rows whose names must equal feature_names().
  static Normalizer load_tsv(const std::filesystem::path& path);
  void save_tsv(const std::filesystem::path& path, const std::string& comment = "") const;

  // Mean and (unbiased) standard deviation over every frame of every clip (frames x 135 each).
  static Normalizer compute(const std::vector<std::vector<double>>& clips);
  // The same over clips made on the fly: `each(visit)` must call visit on every clip, in the
  // same order each time (it is called twice), so the clips need not be held all at once.
  using ClipVisitor = std::function<void(std::span<const double>)>;
  static Normalizer compute_streaming(const std::function<void(const ClipVisitor&)>& each);

  // In place, on frames x 135 numbers.
  void normalize(std::span<double> f) const;
  void unnormalize(std::span<double> f) const;

  static constexpr double kStdEps = 1e-12;  // normalize divides by std + kStdEps

  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& std() const { return std_; }
  bool defined() const { return !mean_.empty(); }

 private:
  void check_rows(size_t n) const;
  std::vector<double> mean_, std_;
};

}  // namespace teach::features
