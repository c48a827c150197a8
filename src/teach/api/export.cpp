#include "teach/api/export.h"

#include <cmath>
#include <sstream>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/formats/bvh.h"
#include "teach/io/bvh_export.h"
#include "teach/io/gltf_export.h"
#include "teach/io/html_viewer.h"
#include "teach/io/result_npz.h"
#include "teach/render/video.h"

namespace teach::io {

std::set<Format> parse_formats(const std::vector<std::string>& lists) {
  std::set<Format> out;
  for (const auto& list : lists) {
    std::stringstream ss(list);
    for (std::string f; std::getline(ss, f, ',');)
      if (!f.empty()) out.insert(parse_format(f));
  }
  if (out.empty()) throw Error("no output format given");
  return out;
}

void check_bvh_scale(const ExportOptions& opt) {
  if (!(opt.bvh_scale > 0 && opt.bvh_scale <= 1000)) throw Error("the BVH scale must be in (0, 1000]");
}

void save_motion(const std::filesystem::path& path, const body::MotionResult& m, Format f, const ExportOptions& opt) {
  body::validate(m);  // every format, so that a motion edited by a caller (bindings) fails in one line
  switch (f) {
    case Format::npz:
      return save_result_npz(path, m);
    case Format::amass:
      return save_amass_npz(path, m);
    case Format::bvh:
      check_bvh_scale(opt);
      return write_smpl_bvh(path, m, opt.bvh_scale);
    case Format::glb:
      return write_glb(path, m);
    case Format::html:
      return write_html_viewer(path, m);
    case Format::mp4:
    case Format::gif: {
      render::RenderOptions r;
      r.width = opt.video_width, r.height = opt.video_height;
      r.progress = opt.video_progress;
      return render::render_video(path, m, r);
    }
  }
}

std::vector<std::filesystem::path> write_exports(const body::MotionResult& m, const std::filesystem::path& base,
                                                 const std::set<Format>& formats, const ExportOptions& opt) {
  std::vector<std::filesystem::path> written;
  for (Format f : formats) {
    written.push_back(export_path(base, f));
    save_motion(written.back(), m, f, opt);
  }
  return written;
}

}  // namespace teach::io

namespace teach {

std::filesystem::path export_path(const std::filesystem::path& base, Format f) {
  if (f == Format::amass) return base.string() + "_amass.npz";
  return base.string() + "." + std::string(to_string(f));
}

Format format_of_path(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  auto ends = [&](const std::string& s) {
    return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
  };
  if (ends("_amass.npz")) return Format::amass;
  std::string ext = path.extension().string();
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext.size() > 1) {
    const std::string e = ext.substr(1);
    for (const auto& n : names_of<Format>())
      if (n == e && e != "amass") return parse_format(e);
  }
  throw Error("cannot tell the format of '" + printable(path.string()) +
              "' from its extension (.npz, _amass.npz, .bvh, .glb, .html, .mp4, .gif)");
}

std::string motion_bytes(const Motion& m, Format f, const ExportOptions& opt) {
  body::validate(m);
  switch (f) {
    case Format::bvh:
      io::check_bvh_scale(opt);
      return formats::format_bvh(io::smpl_bvh(m, opt.bvh_scale));
    case Format::glb:
      return io::glb_bytes(m);
    case Format::html:
      return io::html_viewer(m);
    case Format::npz:
    case Format::amass: {
      const auto path = temp_path_for(std::filesystem::temp_directory_path() / "teach-motion.npz");
      struct Remove {
        std::filesystem::path p;
        ~Remove() {
          std::error_code ec;
          std::filesystem::remove(p, ec);
        }
      } remove{path};
      io::save_motion(path, m, f, opt);
      return read_input(path, InputKind::numpy);
    }
    case Format::mp4:
    case Format::gif:
      break;
  }
  throw Error(std::string(to_string(f)) + " is written to files only");
}

}  // namespace teach
