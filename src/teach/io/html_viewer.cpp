#include "teach/io/html_viewer.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <nlohmann/json.hpp>

#include "teach/body/skeleton.h"
#include "teach/core/atomic_file.h"
#include "teach/core/data_dir.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/io/viewer_assets.h"

namespace teach::io {

namespace {

void replace_all(std::string& s, std::string_view from, std::string_view to) {
  for (size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size()))
    s.replace(pos, from.size(), to);
}

bool is_ident(std::string_view s) {
  if (s.empty() || (s[0] >= '0' && s[0] <= '9')) return false;
  for (char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '$'))
      return false;
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

// Turns three's self-contained ES module build (code, then one `export { a as B, ... };`) into
// a classic script that defines `const THREE` as the module namespace. An inline module script
// could not share its bindings with the viewer code without the same rewriting.
std::string three_as_classic_script(std::string src, const std::filesystem::path& from) {
  const std::string bad = "html viewer: " + from.string() + " is not a self-contained three.js module build";
  // The build must import nothing (three >= 0.171 splits into three.core.js + three.module.js).
  for (const char* imp : {"\nimport{", "\nimport {", "\nimport*", "\nimport *", "\nimport\"", "\nimport '"})
    if (src.find(imp) != std::string::npos) throw Error(bad + " (it imports other modules)");
  const size_t ex = src.rfind("export");
  if (ex == std::string::npos) throw Error(bad + " (no export list)");
  size_t open = ex + 6;
  while (open < src.size() && std::isspace(static_cast<unsigned char>(src[open]))) ++open;
  if (open >= src.size() || src[open] != '{') throw Error(bad + " (the last export is not a list)");
  const size_t close = src.find('}', open);
  if (close == std::string::npos) throw Error(bad + " (unterminated export list)");
  size_t tail = close + 1;
  if (tail < src.size() && src[tail] == ';') ++tail;
  if (!trim(std::string_view(src).substr(tail)).empty()) throw Error(bad + " (code after the export list)");

  std::string ns;
  std::string_view list = std::string_view(src).substr(open + 1, close - open - 1);
  size_t count = 0;
  while (!list.empty()) {
    const size_t comma = list.find(',');
    std::string_view item = trim(list.substr(0, comma));
    list = comma == std::string_view::npos ? std::string_view() : list.substr(comma + 1);
    if (item.empty()) continue;
    std::string_view local = item, name = item;
    if (const size_t as = item.find(" as "); as != std::string_view::npos) {
      local = trim(item.substr(0, as));
      name = trim(item.substr(as + 4));
    }
    if (!is_ident(local) || !is_ident(name)) throw Error(bad + " (export entry '" + std::string(item) + "')");
    ns += (count++ ? "," : "") + std::string(name) + ":" + std::string(local);
  }
  if (count < 100) throw Error(bad + " (only " + std::to_string(count) + " exports)");
  src.resize(ex);
  // Inside a <script> element these sequences would end or confuse the element; in the places
  // where they can occur in valid JS (strings, comments, regular expressions) the escaped forms
  // mean the same.
  replace_all(src, "</script", "<\\/script");
  replace_all(src, "<!--", "<\\!--");
  return "const THREE = (function () {\n\"use strict\";\n" + src + "\nreturn Object.freeze({" + ns + "});\n})();\n";
}

void append_number(std::string& out, double v) {
  char buf[32];
  if (std::abs(v) < 5e-5) v = 0;  // no "-0"
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, 4);
  char* end = r.ptr;
  // Trim trailing zeros (and a bare '.').
  while (end > buf && end[-1] == '0') --end;
  if (end > buf && end[-1] == '.') --end;
  out.append(buf, end);
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

// The motion as the page reads it: Y-up joints in metres, 0.1 mm resolution.
std::string motion_json(const body::MotionResult& m) {
  nlohmann::json head;
  head["format"] = "teach-motion";
  head["version"] = 1;
  head["fps"] = m.fps;
  head["frames"] = m.frames;
  head["up"] = "y";
  head["units"] = "m";
  head["joint_names"] = nlohmann::json::array();
  for (auto n : body::kJointNames) head["joint_names"].push_back(std::string(n));
  head["parents"] = body::kParents;
  head["texts"] = m.texts;
  head["lengths"] = m.lengths;
  std::string s = head.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  s.pop_back();  // '}'
  s += ",\"joints\":[";
  const auto& R = body::kZupToYup;
  for (int64_t t = 0; t < m.frames; ++t) {
    s += t ? ",\n[" : "\n[";
    for (int j = 0; j < body::kNumJoints; ++j) {
      const auto p = m.joint(t, j);
      for (int r = 0; r < 3; ++r) {
        if (j || r) s += ',';
        append_number(s, R[r][0] * p[0] + R[r][1] * p[1] + R[r][2] * p[2]);
      }
    }
    s += ']';
  }
  s += "]}";
  // Safe inside a <script> element; "\/" and "\u0021" are valid JSON escapes.
  replace_all(s, "</", "<\\/");
  replace_all(s, "<!--", "<\\u0021--");
  return s;
}

}  // namespace

std::filesystem::path default_three_dir() { return data_dir() / "three" / "build"; }

std::filesystem::path three_module_path(const std::filesystem::path& dir) {
  for (const char* f : {"three.module.min.js", "three.module.js"})
    if (std::filesystem::is_regular_file(dir / f)) return dir / f;
  throw Error("three.js not found: no three.module.min.js in " + dir.string() +
              " (run scripts/setup.sh for a build tree; it is the build/ folder of the npm package three)");
}

std::string html_viewer(const body::MotionResult& m, const std::filesystem::path& three_dir) {
  body::validate(m);
  const auto three_path = three_module_path(three_dir);
  const std::string three = three_as_classic_script(read_input(three_path, InputKind::viewer_asset), three_path);

  std::string title;
  for (const auto& t : m.texts) title += (title.empty() ? "" : ", then ") + t;
  if (title.empty()) title = "motion";

  std::string h;
  h.reserve(three.size() + m.joints.size() * 8 + 32768);
  h += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width,initial-scale=1\">\n";
  h += "<meta name=\"generator\" content=\"teach " TEACH_VERSION "\">\n";
  h += "<title>teach: " + html_escape(title) + "</title>\n<style>" + std::string(kViewerCss) +
       "</style>\n</head>\n<body>\n";
  // First, so that it also reports errors of the scripts below (a console line of its own).
  h += "<script>window.addEventListener(\"error\", function (e) { console.error(\"teach-viewer: error \" + e.message); "
       "});</script>\n";
  h += "<div id=\"view\"></div>\n";
  h += "<div id=\"brand\"><b>teach</b> &middot; " + std::to_string(m.frames) + " frames &middot; ";
  {
    char fps[32];
    auto r = std::to_chars(fps, fps + sizeof fps, m.fps);
    h.append(fps, r.ptr);
  }
  h += " fps</div>\n";
  h += "<div id=\"caption\"><span class=\"step\"></span><span class=\"text\"></span></div>\n";
  h += "<div id=\"error\"></div>\n";
  h += "<div id=\"panel\">\n<div class=\"row\"><button id=\"play\" type=\"button\"></button>"
       "<div id=\"track\"><input id=\"scrub\" type=\"range\" min=\"0\" max=\"0\" step=\"1\" value=\"0\" "
       "aria-label=\"frame\"></div><span id=\"time\"></span></div>\n"
       "<div id=\"timeline\"></div>\n"
       "<div id=\"hint\">drag to rotate &middot; wheel to zoom &middot; space: play/pause &middot; "
       "&larr;/&rarr;: step &middot; click a prompt to jump to it</div>\n</div>\n";
  h += "<script type=\"application/json\" id=\"teach-motion\">" + motion_json(m) + "</script>\n";
  std::string version = "?";
  try {
    version = nlohmann::json::parse(
                  read_input(three_path.parent_path().parent_path() / "package.json", InputKind::viewer_asset))
                  .value("version", "?");
  } catch (const std::exception&) {  // the version only names the build in a comment
  }
  h += "<script>\n/* three.js " + version + " (npm three, build/" + three_path.filename().string() +
       "), inlined by teach; its license header follows */\n";
  h += three;
  h += "</script>\n<script>";
  h += kViewerJs;
  h += "</script>\n</body>\n</html>\n";
  return h;
}

void write_html_viewer(const std::filesystem::path& path, const body::MotionResult& m) {
  write_file_atomic(path, html_viewer(m));
}

}  // namespace teach::io
