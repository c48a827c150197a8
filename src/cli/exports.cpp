#include "cli/exports.h"

#include <algorithm>
#include <sstream>

#include "teach/core/error.h"
#include "teach/io/bvh_export.h"
#include "teach/io/gltf_export.h"
#include "teach/io/html_viewer.h"
#include "teach/io/result_npz.h"
#include "teach/render/video.h"

namespace teach::cli {

namespace {
const std::vector<std::string> kFormats = {"npz", "amass", "bvh", "glb", "html", "mp4", "gif"};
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
                                       const std::set<std::string>& formats, double bvh_scale) {
  std::vector<std::string> written;
  auto with = [&](const std::string& suffix) { return base.string() + suffix; };
  if (formats.count("npz")) io::save_result_npz(with(".npz"), m), written.push_back(with(".npz"));
  if (formats.count("amass")) io::save_amass_npz(with("_amass.npz"), m), written.push_back(with("_amass.npz"));
  if (formats.count("bvh")) io::write_smpl_bvh(with(".bvh"), m, bvh_scale), written.push_back(with(".bvh"));
  if (formats.count("glb")) io::write_glb(with(".glb"), m), written.push_back(with(".glb"));
  if (formats.count("html")) io::write_html_viewer(with(".html"), m), written.push_back(with(".html"));
  for (const char* video : {"mp4", "gif"})
    if (formats.count(video)) {
      const auto path = with(std::string(".") + video);
      render::render_video(path, m);
      written.push_back(path);
    }
  return written;
}

}  // namespace teach::cli
