#include "teach/teach.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "teach/core/error.h"
#include "teach/core/input_file.h"

namespace teach {
namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
}

// One CSV row: fields separated by commas, "quoted" fields may hold commas and "" quotes.
std::vector<std::string> csv_fields(const std::string& line, const std::string& where) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        out.back() += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  if (quoted) throw Error(where + ": unterminated quote");
  return out;
}

// Standard input has no extension: JSON starts with '{'; otherwise the first line that is
// neither empty nor a comment tells "text # seconds" lines (it has a '#') from CSV.
std::string stdin_format(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') return ".json";
  std::stringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const std::string l = trim(line);
    if (l.empty() || l[0] == '#') continue;
    return l.find('#') == std::string::npos ? ".csv" : ".txt";
  }
  return ".txt";
}

// Seconds given as text -> frames, with a one-line error naming the bad value.
int64_t seconds_to_frames(const std::string& value, const std::string& where, double fps) {
  const std::string v = trim(value);
  double s = 0;
  auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), s);
  if (v.empty() || ec != std::errc() || p != v.data() + v.size() || !std::isfinite(s))
    throw Error(where + ": '" + printable(value) + "' is not a duration in seconds");
  if (s <= 0) throw Error(where + ": the duration must be positive, got " + v + " s");
  if (s > 3600) throw Error(where + ": " + v + " s is longer than an hour");
  return int64_t(std::llround(s * fps));
}

}  // namespace

int64_t seconds_to_frames(double s, const std::string& where, double fps) {
  if (!std::isfinite(s)) throw Error(where + ": the duration is not a finite number of seconds");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", s);
  return seconds_to_frames(std::string(buf), where, fps);
}

std::vector<Action> actions_from_args(const std::vector<std::string>& args, double fps) {
  if (args.empty())
    throw Error("generate: give actions as TEXT SECONDS pairs, e.g. \"walk forward\" 2.5 \"sit down\" 2");
  if (args.size() % 2 != 0)
    throw Error("generate: actions come in TEXT SECONDS pairs; '" + printable(args.back()) + "' has no duration");
  std::vector<Action> out;
  for (size_t i = 0; i < args.size(); i += 2)
    out.push_back({trim(args[i]),
                   seconds_to_frames(
                       args[i + 1], "action " + std::to_string(i / 2 + 1) + " (\"" + printable(args[i]) + "\")", fps)});
  return out;
}

std::vector<Action> actions_from_file(const std::filesystem::path& path, double fps) {
  const std::string text = read_input(path, InputKind::prompts);
  const bool stdin_input = path == "-";
  const std::string file = stdin_input ? "standard input" : path.string();
  const std::string ext = stdin_input ? stdin_format(text) : path.extension().string();
  std::vector<Action> out;
  if (ext == ".json") {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception&) {
      throw Error("generate: " + file + ": invalid JSON");
    }
    if (!j.is_object() || !j.contains("text") || !j.contains("lengths") || !j["text"].is_array() ||
        !j["lengths"].is_array())
      throw Error("generate: " + file + ": expected {\"text\": [...], \"lengths\": [...]} (lengths in frames)");
    if (j["text"].size() != j["lengths"].size())
      throw Error("generate: " + file + ": " + std::to_string(j["text"].size()) + " texts but " +
                  std::to_string(j["lengths"].size()) + " lengths");
    for (size_t i = 0; i < j["text"].size(); ++i) {
      const auto& t = j["text"][i];
      const auto& l = j["lengths"][i];
      if (!t.is_string()) throw Error("generate: " + file + ": text " + std::to_string(i) + " is not a string");
      if (!l.is_number_integer() || l.get<int64_t>() < 1 || l.get<int64_t>() > 108000)
        throw Error("generate: " + file + ": length " + std::to_string(i) +
                    " must be a positive whole number of frames");
      out.push_back({trim(t.get<std::string>()), l.get<int64_t>()});
    }
  } else {
    std::stringstream lines(text);
    std::string line;
    int lineno = 0;
    const bool csv = ext == ".csv";
    while (std::getline(lines, line)) {
      ++lineno;
      const std::string where = "generate: " + file + ":" + std::to_string(lineno);
      const std::string l = trim(line);
      if (l.empty()) continue;
      if (csv) {
        auto f = csv_fields(l, where);
        if (lineno == 1 && f.size() == 2 && trim(f[0]) == "text") continue;  // header
        if (f.size() != 2) throw Error(where + ": expected 'text,seconds'");
        out.push_back({trim(f[0]), seconds_to_frames(f[1], where, fps)});
      } else {
        const auto hash = l.rfind('#');
        if (hash == 0) continue;  // a comment line
        if (hash == std::string::npos) throw Error(where + ": expected 'text # seconds'");
        out.push_back({trim(l.substr(0, hash)), seconds_to_frames(l.substr(hash + 1), where, fps)});
      }
    }
  }
  if (out.empty()) throw Error("generate: " + file + " holds no actions");
  return out;
}

}  // namespace teach
