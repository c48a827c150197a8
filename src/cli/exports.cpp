#include "cli/exports.h"

#include <algorithm>
#include <sstream>

#include "teach/core/error.h"
#include "teach/io/result_npz.h"

namespace teach::cli {

namespace {
const std::vector<std::string> kFormats = {"npz", "amass"};
}

std::set<std::string> parse_formats(const std::string& list) {
  std::set<std::string> out;
  std::stringstream ss(list);
  for (std::string f; std::getline(ss, f, ',');) {
    if (f.empty()) continue;
    if (std::find(kFormats.begin(), kFormats.end(), f) == kFormats.end()) {
      std::string known;
      for (const auto& k : kFormats) known += (known.empty() ? "" : ", ") + k;
      throw Error("unknown output format '" + f + "' (known: " + known + ")");
    }
    out.insert(f);
  }
  if (out.empty()) throw Error("no output format given");
  return out;
}

std::vector<std::string> write_exports(const io::MotionResult& m, const std::filesystem::path& base,
                                       const std::set<std::string>& formats, double /*bvh_scale*/) {
  std::vector<std::string> written;
  auto with = [&](const std::string& suffix) { return base.string() + suffix; };
  if (formats.count("npz")) io::save_result_npz(with(".npz"), m), written.push_back(with(".npz"));
  if (formats.count("amass")) io::save_amass_npz(with("_amass.npz"), m), written.push_back(with("_amass.npz"));
  return written;
}

}  // namespace teach::cli
