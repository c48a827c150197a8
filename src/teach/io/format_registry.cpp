#include "teach/io/format_registry.h"

#include <algorithm>
#include <mutex>
#include <utility>

#include "teach/core/atomic_file.h"
#include "teach/core/enums.h"
#include "teach/core/error.h"
#include "teach/formats/bvh.h"
#include "teach/io/bvh_export.h"
#include "teach/io/gltf_export.h"
#include "teach/io/html_viewer.h"
#include "teach/io/result_npz.h"
#include "teach/render/video.h"

namespace teach::io {
namespace {

void check_bvh_scale(const ExportOptions& opt) {
  if (!(opt.bvh_scale > 0 && opt.bvh_scale <= 1000)) throw Error("the BVH scale must be in (0, 1000]");
}

void render(const std::filesystem::path& path, const body::MotionResult& m, const ExportOptions& opt) {
  render::RenderOptions r;
  r.width = opt.video_width, r.height = opt.video_height;
  r.progress = opt.video_progress;
  render::render_video(path, m, r);
}

// The built-ins, one line each (in teach::Format's order).
std::vector<FormatSpec> builtins() {
  using M = const body::MotionResult&;
  using O = const ExportOptions&;
  auto bytes_to_file = [](std::string (*bytes)(M, O)) {
    return [bytes](const std::filesystem::path& p, M m, O o) { write_file_atomic(p, bytes(m, o)); };
  };
  const auto npz = +[](M m, O) { return result_npz_bytes(m); };
  const auto amass = +[](M m, O) { return amass_npz_bytes(m); };
  const auto bvh = +[](M m, O o) {
    check_bvh_scale(o);
    return formats::format_bvh(smpl_bvh(m, o.bvh_scale));
  };
  const auto glb = +[](M m, O) { return glb_bytes(m); };
  const auto html = +[](M m, O) { return html_viewer(m); };
  return {
      {"npz", ".npz", "application/x-npz", bytes_to_file(npz), npz, true},
      {"amass", "_amass.npz", "application/x-npz", bytes_to_file(amass), amass, false},
      {"bvh", ".bvh", "application/x-bvh", bytes_to_file(bvh), bvh, true},
      {"glb", ".glb", "model/gltf-binary", bytes_to_file(glb), glb, true},
      {"html", ".html", "text/html; charset=utf-8", bytes_to_file(html), html, true},
      {"mp4", ".mp4", "video/mp4", render, {}, false},
      {"gif", ".gif", "image/gif", render, {}, false},
  };
}

struct Registry {
  std::mutex mu;
  std::vector<FormatSpec> specs = builtins();
};
Registry& registry() {
  static Registry r;
  return r;
}

std::string known_names(const std::vector<FormatSpec>& specs) {
  std::string s;
  for (const auto& f : specs) s += (s.empty() ? "" : ", ") + f.name;
  return s;
}

}  // namespace

std::vector<FormatSpec> format_specs() {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mu);
  return r.specs;
}

void register_format(FormatSpec spec) {
  if (spec.name.empty() || spec.suffix.empty() || !spec.write_file)
    throw Error("register_format: a format needs a name, a suffix and a file writer");
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mu);
  for (const auto& f : r.specs)
    if (f.name == spec.name || f.suffix == spec.suffix)
      throw Error("register_format: '" + printable(spec.name) + "' (" + printable(spec.suffix) +
                  ") is taken by format '" + f.name + "'");
  r.specs.push_back(std::move(spec));
}

FormatSpec format_spec(std::string_view name) {
  const auto specs = format_specs();
  for (const auto& f : specs)
    if (f.name == name) return f;
  throw Error("unknown output format '" + printable(name) + "' (known: " + known_names(specs) + ")");
}

FormatSpec format_spec(Format f) { return format_spec(to_string(f)); }

FormatSpec format_spec_of_path(const std::filesystem::path& path) {
  std::string name = path.filename().string();
  for (auto& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
  const auto specs = format_specs();
  const FormatSpec* best = nullptr;
  for (const auto& f : specs)
    if (name.size() > f.suffix.size() && name.ends_with(f.suffix) && (!best || f.suffix.size() > best->suffix.size()))
      best = &f;
  if (best) return *best;
  std::string suffixes;
  for (const auto& f : specs) suffixes += (suffixes.empty() ? "" : ", ") + f.suffix;
  throw Error("cannot tell the format of '" + printable(path.string()) + "' from its extension (" + suffixes + ")");
}

void save_motion(const std::filesystem::path& path, const body::MotionResult& m, const FormatSpec& f,
                 const ExportOptions& opt) {
  body::validate(m);
  f.write_file(path, m, opt);
}

std::string motion_bytes(const body::MotionResult& m, const FormatSpec& f, const ExportOptions& opt) {
  body::validate(m);
  if (!f.write_bytes) throw Error(f.name + " is written to files only");
  return f.write_bytes(m, opt);
}

}  // namespace teach::io

namespace teach {

std::vector<FormatInfo> format_infos() {
  std::vector<FormatInfo> out;
  for (const auto& f : io::format_specs())
    out.push_back({f.name, f.suffix, f.content_type, bool(f.write_bytes), f.on_web});
  return out;
}

void register_format(const FormatInfo& info, std::function<std::string(const Motion&, const ExportOptions&)> bytes) {
  if (!bytes) throw Error("register_format: '" + printable(info.name) + "' has no writer");
  auto file = [bytes](const std::filesystem::path& p, const Motion& m, const ExportOptions& o) {
    write_file_atomic(p, bytes(m, o));
  };
  io::register_format({info.name, info.suffix, info.content_type, file, std::move(bytes), info.on_web});
}

std::filesystem::path export_path(const std::filesystem::path& base, const std::string& format) {
  return base.string() + io::format_spec(format).suffix;
}

std::string format_of_path(const std::filesystem::path& path) { return io::format_spec_of_path(path).name; }

std::vector<std::string> parse_formats(const std::vector<std::string>& lists) {
  std::vector<std::string> out;
  const auto specs = io::format_specs();
  for (const auto& list : lists) {
    std::string item;
    for (size_t i = 0; i <= list.size(); ++i) {
      if (i < list.size() && list[i] != ',') {
        item += list[i];
        continue;
      }
      if (!item.empty()) {
        io::format_spec(item);  // a one-line error for an unknown name
        if (std::find(out.begin(), out.end(), item) == out.end()) out.push_back(item);
      }
      item.clear();
    }
  }
  if (out.empty()) throw Error("no output format given");
  // In the registry's order, as the files are listed.
  std::vector<std::string> ordered;
  for (const auto& f : specs)
    if (std::find(out.begin(), out.end(), f.name) != out.end()) ordered.push_back(f.name);
  return ordered;
}

void save(const Motion& m, const std::filesystem::path& path, const std::string& format, const ExportOptions& opt) {
  io::save_motion(path, m, io::format_spec(format), opt);
}

void save(const Motion& m, const std::filesystem::path& path, const ExportOptions& opt) {
  io::save_motion(path, m, io::format_spec_of_path(path), opt);
}

std::string motion_bytes(const Motion& m, const std::string& format, const ExportOptions& opt) {
  return io::motion_bytes(m, io::format_spec(format), opt);
}

}  // namespace teach
