#include "teach/formats/request.h"

#include <cmath>

#include "teach/core/error.h"

namespace teach::formats {
namespace {

[[noreturn]] void bad(const std::string& message, std::optional<int> action = std::nullopt) {
  throw ApiError{400, "invalid_request", message, action};
}

void check_body_size(std::string_view body, const Limits& limits) {
  if (body.size() > limits.body_bytes)
    throw ApiError{413, "body_too_large",
                   "the body has " + std::to_string(body.size()) + " bytes, over the limit of " +
                       std::to_string(limits.body_bytes)};
}

std::string known_formats(const std::vector<ServedFormat>& served) {
  std::string s(kJsonFormat);
  for (const auto& f : served) s += ", " + f.name;
  return s;
}

// JSON numbers that are whole and fit: 3 and 3.0 are fine, 3.5, 1e300 and "3" are not.
int64_t whole(const nlohmann::json& v, const std::string& field, int64_t lo, int64_t hi) {
  const std::string range = "'" + field + "' must be " + std::to_string(lo) + ".." + std::to_string(hi);
  double d = 0;
  if (v.is_number_unsigned()) {
    if (v.get<uint64_t>() > uint64_t(hi)) bad(range);
    d = double(v.get<uint64_t>());
  } else if (v.is_number_integer()) {
    d = double(v.get<int64_t>());
  } else if (v.is_number_float()) {
    d = v.get<double>();
    if (!std::isfinite(d) || d != std::floor(d)) bad("'" + field + "' must be a whole number");
  } else {
    bad("'" + field + "' must be a number");
  }
  if (d < double(lo) || d > double(hi)) bad(range);
  return int64_t(d);
}

}  // namespace

nlohmann::json ApiError::to_json() const {
  nlohmann::json e = {{"code", code}, {"message", message}};
  if (action) e["action"] = *action;
  return {{"error", e}};
}

nlohmann::json Limits::to_json() const {
  return {{"body_bytes", body_bytes},
          {"max_actions", max_actions},
          {"max_text_bytes", max_text_bytes},
          {"max_action_seconds", max_action_seconds},
          {"max_total_seconds", max_total_seconds},
          {"max_samples", max_samples},
          {"deadline_seconds", deadline_seconds}};
}

GenerateRequest parse_generate_request(std::string_view body, const Limits& limits,
                                       const std::vector<ServedFormat>& served, RequestUse use) {
  check_body_size(body, limits);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(body);
  } catch (const nlohmann::json::exception& e) {
    // nlohmann's message names the byte where parsing stopped (invalid UTF-8 included).
    std::string what = e.what();
    const auto colon = what.find(": ");
    throw ApiError{400, "invalid_json",
                   "the body is not JSON" + (colon == std::string::npos ? "" : what.substr(colon))};
  }
  if (!j.is_object()) bad("the body must be a JSON object");
  GenerateRequest r;
  for (const auto& [key, v] : j.items()) {
    if (use == RequestUse::append && key != "actions" && key != "format")
      bad("unknown field '" + printable(key, 40) +
          "' (an append takes actions and format; the options are the session's)");
    if (use == RequestUse::open_session && (key == "actions" || key == "samples" || key == "format"))
      bad("unknown field '" + printable(key, 40) +
          "' (a session takes its actions one by one: POST /v1/sessions/{id}/actions)");
    if (key == "model") {
      if (!v.is_string()) bad("'model' must be a string");
      r.model = v.get<std::string>();
    } else if (key == "actions") {
      if (!v.is_array()) bad("'actions' must be an array of {\"text\", \"seconds\"}");
      if (v.empty()) bad("'actions' is empty: give at least one action");
      if (v.size() > size_t(limits.max_actions))
        bad(std::to_string(v.size()) + " actions, over the limit of " + std::to_string(limits.max_actions));
      double total = 0;
      for (size_t i = 0; i < v.size(); ++i) {
        const auto& a = v[i];
        const int at = int(i);
        const std::string name = "actions[" + std::to_string(i) + "]";
        if (!a.is_object()) bad(name + " must be an object {\"text\", \"seconds\"}", at);
        for (const auto& [k, _] : a.items())
          if (k != "text" && k != "seconds") bad(name + ": unknown field '" + printable(k, 40) + "'", at);
        if (!a.contains("text") || !a["text"].is_string()) bad(name + ".text must be a string", at);
        if (!a.contains("seconds") || !a["seconds"].is_number()) bad(name + ".seconds must be a number", at);
        std::string text = a["text"].get<std::string>();
        const double s = a["seconds"].get<double>();
        if (text.find_first_not_of(" \t\r\n") == std::string::npos) bad(name + ".text is empty", at);
        if (text.size() > limits.max_text_bytes)
          bad(name + ".text has " + std::to_string(text.size()) + " bytes, over the limit of " +
                  std::to_string(limits.max_text_bytes),
              at);
        if (!std::isfinite(s) || s <= 0) bad(name + ".seconds must be a positive number", at);
        if (s > limits.max_action_seconds)
          bad(name + ".seconds is over the limit of " + std::to_string(int(limits.max_action_seconds)) + " s", at);
        total += s;
        r.actions.emplace_back(std::move(text), s);
      }
      if (total > limits.max_total_seconds)
        bad("the actions last " + std::to_string(int(std::ceil(total))) + " s, over the limit of " +
            std::to_string(int(limits.max_total_seconds)) + " s");
    } else if (key == "seed") {
      r.seed = uint64_t(whole(v, "seed", 0, int64_t(1) << 53));  // JSON numbers are exact to 2^53
    } else if (key == "samples") {
      r.samples = int(whole(v, "samples", 1, limits.max_samples));
    } else if (key == "slerp") {
      if (!v.is_null()) r.slerp = whole(v, "slerp", 0, 120);
    } else if (key == "align") {
      if (!v.is_string()) bad("'align' must be a string");
      try {
        r.align = parse_align(v.get<std::string>());
      } catch (const Error& e) {
        bad(std::string("'align': ") + e.what());
      }
    } else if (key == "mean") {
      if (!v.is_boolean()) bad("'mean' must be true or false");
      r.mean = v.get<bool>();
    } else if (key == "ground") {
      if (!v.is_boolean()) bad("'ground' must be true or false");
      r.ground = v.get<bool>();
    } else if (key == "format") {
      if (!v.is_string()) bad("'format' must be a string");
      const std::string name = v.get<std::string>();
      bool found = name == kJsonFormat;
      for (const auto& f : served) found = found || f.name == name;
      if (!found) bad("unknown format '" + printable(name, 40) + "' (known: " + known_formats(served) + ")");
      r.format = name;
    } else {
      bad("unknown field '" + printable(key, 40) + "'");
    }
  }
  if (r.actions.empty() && use != RequestUse::open_session) bad("'actions' is missing");
  if (use == RequestUse::append && r.actions.size() != 1) bad("an append takes one action; send the next one after it");
  return r;
}

std::vector<std::string> parse_explain_request(std::string_view body, const Limits& limits) {
  check_body_size(body, limits);
  const nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("prompts") || !j["prompts"].is_array() || j.size() != 1)
    bad("expected {\"prompts\": [\"text\", ...]}");
  if (j["prompts"].size() > size_t(limits.max_actions))
    bad("more prompts than the limit of " + std::to_string(limits.max_actions));
  std::vector<std::string> prompts;
  for (const auto& p : j["prompts"]) {
    if (!p.is_string() || p.get<std::string>().size() > limits.max_text_bytes)
      bad("each prompt must be a string of at most " + std::to_string(limits.max_text_bytes) + " bytes");
    prompts.push_back(p.get<std::string>());
  }
  return prompts;
}

std::string format_from_accept(std::string_view accept, const std::vector<ServedFormat>& served) {
  if (accept.empty()) return std::string(kJsonFormat);
  // The first media type of the list that we have (q-values are not weighed: clients of this
  // API ask for one type).
  size_t pos = 0;
  while (pos <= accept.size()) {
    size_t end = accept.find(',', pos);
    if (end == std::string_view::npos) end = accept.size();
    std::string_view t = accept.substr(pos, end - pos);
    if (const auto semi = t.find(';'); semi != std::string_view::npos) t = t.substr(0, semi);
    while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
    while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
    if (t == "*/*" || t == "application/*" || t == "application/json") return std::string(kJsonFormat);
    for (const auto& f : served)
      if (t == std::string_view(f.content_type).substr(0, f.content_type.find(';'))) return f.name;
    pos = end + 1;
  }
  throw ApiError{406, "not_acceptable",
                 "Accept '" + printable(accept, 80) + "' names no format this API writes (" + known_formats(served) +
                     "; or \"format\" in the body)"};
}

}  // namespace teach::formats
