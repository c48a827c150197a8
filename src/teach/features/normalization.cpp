#include "teach/features/normalization.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/features/rfeats.h"

namespace teach::features {
namespace {

double parse_double(const std::string& s, const std::string& where) {
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v))
    throw Error(where + ": '" + s + "' is not a finite number");
  return v;
}

}  // namespace

Normalizer::Normalizer(std::vector<double> mean, std::vector<double> std)
    : mean_(std::move(mean)), std_(std::move(std)) {
  if (mean_.size() != size_t(kFeatureDim) || std_.size() != size_t(kFeatureDim))
    throw Error("normalizer: mean and std must have 135 numbers each, got " + std::to_string(mean_.size()) + " and " +
                std::to_string(std_.size()));
  for (int i = 0; i < kFeatureDim; ++i)
    if (!std::isfinite(mean_[i]) || !std::isfinite(std_[i]) || std_[i] < 0)
      throw Error("normalizer: statistics must be finite with std >= 0");
}

Normalizer Normalizer::load_tsv(const std::filesystem::path& path) {
  std::istringstream in(read_input(path, InputKind::statistics));
  const auto& names = feature_names();
  std::vector<double> mean, std;
  std::string line;
  int lineno = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::string where = "stats: " + path.string() + ":" + std::to_string(lineno);
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, '\t');) cols.push_back(c);
    if (!header) {
      if (cols != std::vector<std::string>{"idx", "name", "mean", "std"})
        throw Error(where + ": expected the header 'idx<TAB>name<TAB>mean<TAB>std'");
      header = true;
      continue;
    }
    if (cols.size() != 4) throw Error(where + ": expected 4 tab-separated columns, got " + std::to_string(cols.size()));
    const size_t i = mean.size();
    if (i >= names.size()) throw Error(where + ": more than 135 rows");
    if (cols[0] != std::to_string(i))
      throw Error(where + ": expected idx " + std::to_string(i) + ", got '" + cols[0] + "'");
    if (cols[1] != names[i])
      throw Error(where + ": dimension " + std::to_string(i) + " should be '" + names[i] + "', got '" + cols[1] + "'");
    mean.push_back(parse_double(cols[2], where));
    std.push_back(parse_double(cols[3], where));
    if (std.back() < 0) throw Error(where + ": negative std");
  }
  if (!header) throw Error("stats: " + path.string() + ": no header line (empty file?)");
  if (mean.size() != names.size())
    throw Error("stats: " + path.string() + ": expected 135 rows, got " + std::to_string(mean.size()));
  return Normalizer(std::move(mean), std::move(std));
}

void Normalizer::save_tsv(const std::filesystem::path& path, const std::string& comment) const {
  if (!defined()) throw Error("stats: nothing to save");
  std::ostringstream out;
  out.precision(17);
  if (!comment.empty()) out << "# " << comment << "\n";
  out << "# normalize: (x-mean)/(std+1e-12)\nidx\tname\tmean\tstd\n";
  const auto& names = feature_names();
  for (int i = 0; i < kFeatureDim; ++i) out << i << '\t' << names[i] << '\t' << mean_[i] << '\t' << std_[i] << '\n';
  write_file_atomic(path, out.str());
}

Normalizer Normalizer::compute(const std::vector<std::vector<double>>& clips) {
  if (clips.empty()) throw Error("stats: no clips to compute statistics from");
  return compute_streaming([&](const ClipVisitor& visit) {
    for (const auto& c : clips) visit(c);
  });
}

Normalizer Normalizer::compute_streaming(const std::function<void(const ClipVisitor&)>& each) {
  int64_t n = 0;
  std::vector<double> sum(kFeatureDim, 0.0);
  each([&](std::span<const double> c) {
    if (c.size() % kFeatureDim)
      throw Error("stats: each clip must be frames x 135 numbers, got " + std::to_string(c.size()));
    for (size_t i = 0; i < c.size(); ++i) sum[i % kFeatureDim] += c[i];
    n += int64_t(c.size() / kFeatureDim);
  });
  if (n < 2) throw Error("stats: need at least 2 frames, got " + std::to_string(n));
  std::vector<double> mean(kFeatureDim), var(kFeatureDim, 0.0);
  for (int d = 0; d < kFeatureDim; ++d) mean[d] = sum[d] / double(n);
  each([&](std::span<const double> c) {  // two passes: the squares of centred values, not E[x^2] - E[x]^2
    for (size_t i = 0; i < c.size(); ++i) {
      const double x = c[i] - mean[i % kFeatureDim];
      var[i % kFeatureDim] += x * x;
    }
  });
  for (auto& v : var) v = std::sqrt(v / double(n - 1));
  return Normalizer(std::move(mean), std::move(var));
}

void Normalizer::check_rows(size_t n) const {
  if (!defined()) throw Error("normalizer: no statistics loaded");
  if (n % kFeatureDim) throw Error("normalizer: expected frames x 135 numbers, got " + std::to_string(n));
}

void Normalizer::normalize(std::span<double> f) const {
  check_rows(f.size());
  for (size_t i = 0; i < f.size(); ++i) f[i] = (f[i] - mean_[i % kFeatureDim]) / (std_[i % kFeatureDim] + kStdEps);
}

void Normalizer::unnormalize(std::span<double> f) const {
  check_rows(f.size());
  for (size_t i = 0; i < f.size(); ++i) f[i] = f[i] * (std_[i % kFeatureDim] + kStdEps) + mean_[i % kFeatureDim];
}

}  // namespace teach::features
