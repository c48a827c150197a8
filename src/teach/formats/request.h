// The HTTP API's generate request: parsed and checked against the server's limits before any
// model work, so that nothing a client sends reaches the generator unchecked. Transport-free
// (fuzz/fuzz_serve_request.cpp runs it on arbitrary bodies).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/core/enums.h"
#include "teach/teach.hpp"

namespace teach::formats {

// What a response can be: "json" (every sample), or a format the server writes in memory (one
// sample; html: the self-contained viewer that teach generate writes, which the web app plays),
// by its name; the server passes its formats (the format registry's, io/format_registry.h).
struct ServedFormat {
  std::string name, content_type;
};
inline constexpr std::string_view kJsonFormat = "json";

// An error the client caused (or the server's state, for 503/504), sent as
// {"error": {"code": ..., "message": ...}} with `status`. `action`: the index of the action it
// concerns, where there is one (the web app shows the message beside it).
struct ApiError {
  ApiError(int s, std::string c, std::string m, std::optional<int> a = std::nullopt)
      : status(s), code(std::move(c)), message(std::move(m)), action(a) {}
  int status;
  std::string code, message;
  std::optional<int> action;
  nlohmann::json to_json() const;
};

// Every bound the server puts on a request; reported by GET /v1/models.
struct Limits {
  size_t body_bytes = 64 * 1024;
  int max_actions = 32;
  size_t max_text_bytes = 500;
  double max_action_seconds = 20;
  double max_total_seconds = 120;
  int max_samples = 4;
  double deadline_seconds = 30;  // waiting for a worker included
  nlohmann::json to_json() const;
};

struct GenerateRequest {
  std::string model;                                    // empty: the server's first model
  std::vector<std::pair<std::string, double>> actions;  // text, seconds
  uint64_t seed = 0;
  int samples = 1;
  std::optional<int64_t> slerp;  // frames; none: the model's default
  Align align = Align::full;
  bool mean = false;
  bool ground = true;
  std::optional<std::string> format;  // "json" or a served format's name; none: from the Accept header
};

// Which request the body is: POST /v1/generate's (actions required), POST /v1/sessions' (a
// session's model and options: no actions, samples or format), or POST /v1/sessions/{id}/actions'
// (one action, and a format).
enum class RequestUse : uint8_t { generate, open_session, append };

// Throws ApiError (400: not JSON, wrong types, unknown fields or formats, values out of the limits).
GenerateRequest parse_generate_request(std::string_view body, const Limits& limits,
                                       const std::vector<ServedFormat>& served, RequestUse use = RequestUse::generate);

// POST /v1/explain's {"prompts": ["text", ...]} under the same limits (body size, prompts as
// many as actions, text bytes); throws ApiError 400/413.
std::vector<std::string> parse_explain_request(std::string_view body, const Limits& limits);

// The format an Accept header asks for ("*/*" and an empty header: "json"); throws ApiError 406.
std::string format_from_accept(std::string_view accept, const std::vector<ServedFormat>& served);

}  // namespace teach::formats
