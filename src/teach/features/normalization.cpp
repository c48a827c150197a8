#include "teach/features/normalization.h"

#include <torch/torch.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/features/rfeats.h"

namespace teach::features {
namespace {

constexpr double kStdEps = 1e-12;

double parse_double(const std::string& s, const std::string& where) {
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v))
    throw Error(where + ": '" + s + "' is not a finite number");
  return v;
}

}  // namespace

Normalizer::Normalizer(at::Tensor mean, at::Tensor std) : mean_(std::move(mean)), std_(std::move(std)) {
  if (mean_.sizes() != at::IntArrayRef({kFeatureDim}) || std_.sizes() != at::IntArrayRef({kFeatureDim}))
    throw Error("normalizer: mean and std must be (135,), got " + c10::str(mean_.sizes()) + " and " +
                c10::str(std_.sizes()));
  mean_ = mean_.to(torch::kFloat64).contiguous();
  std_ = std_.to(torch::kFloat64).contiguous();
  if (!torch::isfinite(mean_).all().item<bool>() || !torch::isfinite(std_).all().item<bool>() ||
      (std_ < 0).any().item<bool>())
    throw Error("normalizer: statistics must be finite with std >= 0");
}

Normalizer Normalizer::load_tsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error("stats: cannot open " + path.string());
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
    if (cols[0] != std::to_string(i)) throw Error(where + ": expected idx " + std::to_string(i) + ", got '" + cols[0] + "'");
    if (cols[1] != names[i]) throw Error(where + ": dimension " + std::to_string(i) + " should be '" + names[i] + "', got '" + cols[1] + "'");
    mean.push_back(parse_double(cols[2], where));
    std.push_back(parse_double(cols[3], where));
    if (std.back() < 0) throw Error(where + ": negative std");
  }
  if (!header) throw Error("stats: " + path.string() + ": no header line (empty file?)");
  if (mean.size() != names.size())
    throw Error("stats: " + path.string() + ": expected 135 rows, got " + std::to_string(mean.size()));
  auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  return Normalizer(torch::tensor(mean, opts), torch::tensor(std, opts));
}

void Normalizer::save_tsv(const std::filesystem::path& path, const std::string& comment) const {
  if (!defined()) throw Error("stats: nothing to save");
  std::ostringstream out;
  out.precision(17);
  if (!comment.empty()) out << "# " << comment << "\n";
  out << "# normalize: (x-mean)/(std+1e-12)\nidx\tname\tmean\tstd\n";
  const auto& names = feature_names();
  auto m = mean_.accessor<double, 1>();
  auto s = std_.accessor<double, 1>();
  for (int i = 0; i < kFeatureDim; ++i) out << i << '\t' << names[i] << '\t' << m[i] << '\t' << s[i] << '\n';
  write_file_atomic(path, out.str());
}

Normalizer Normalizer::compute(const std::vector<at::Tensor>& clips) {
  if (clips.empty()) throw Error("stats: no clips to compute statistics from");
  std::vector<at::Tensor> flat;
  for (const auto& c : clips) {
    if (c.dim() != 2 || c.size(1) != kFeatureDim)
      throw Error("stats: each clip must be (T, 135), got " + c10::str(c.sizes()));
    flat.push_back(c.to(torch::kFloat64));
  }
  auto all = torch::cat(flat, 0);
  if (all.size(0) < 2) throw Error("stats: need at least 2 frames, got " + std::to_string(all.size(0)));
  return Normalizer(all.mean(0), all.std(0, /*unbiased=*/true));
}

at::Tensor Normalizer::normalize(const at::Tensor& f) const {
  if (!defined()) throw Error("normalizer: no statistics loaded");
  return (f - mean_.to(f.dtype())) / (std_.to(f.dtype()) + kStdEps);
}

at::Tensor Normalizer::unnormalize(const at::Tensor& f) const {
  if (!defined()) throw Error("normalizer: no statistics loaded");
  return f * (std_.to(f.dtype()) + kStdEps) + mean_.to(f.dtype());
}

}  // namespace teach::features
