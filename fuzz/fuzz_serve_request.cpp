// teach serve's request parsers: the whole body of a POST /v1/generate or /v1/explain, and the
// Accept header.
// What they accept must lie within the limits they were given; what they refuse is an ApiError with
// a 4xx status and a one-line message.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "fuzz_util.h"
#include "teach/formats/request.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::formats;
  const std::string_view body(reinterpret_cast<const char*>(data), size);
  const Limits limits;
  static const std::vector<ServedFormat> served = {{"npz", "application/octet-stream"}, {"glb", "model/gltf-binary"}};
  auto refused = [](const ApiError& e) {
    if (e.status < 400 || e.status > 499 || e.message.find_first_of("\n\r") != std::string::npos) {
      std::fprintf(stderr, "bad refusal %d: %s\n", e.status, e.message.c_str());
      std::abort();
    }
  };
  try {
    const GenerateRequest r = parse_generate_request(body, limits, served);
    double total = 0;
    if (r.actions.empty() || r.actions.size() > size_t(limits.max_actions))
      teach::fuzz::invariant_failed("an accepted request has no or too many actions");
    for (const auto& [text, s] : r.actions) {
      if (!std::isfinite(s) || s <= 0 || s > limits.max_action_seconds || text.size() > limits.max_text_bytes)
        teach::fuzz::invariant_failed("an accepted action is out of the limits");
      total += s;
    }
    if (total > limits.max_total_seconds) teach::fuzz::invariant_failed("accepted actions last too long");
    if (r.samples < 1 || r.samples > limits.max_samples) teach::fuzz::invariant_failed("samples out of range");
    if (r.slerp && (*r.slerp < 0 || *r.slerp > 120)) teach::fuzz::invariant_failed("slerp out of range");
  } catch (const ApiError& e) {
    refused(e);
  }
  try {
    const auto prompts = parse_explain_request(body, limits);
    if (prompts.size() > size_t(limits.max_actions)) teach::fuzz::invariant_failed("too many prompts accepted");
    for (const auto& p : prompts)
      if (p.size() > limits.max_text_bytes) teach::fuzz::invariant_failed("an accepted prompt is too long");
  } catch (const ApiError& e) {
    refused(e);
  }
  try {
    format_from_accept(body.substr(0, 200), served);
  } catch (const ApiError& e) {
    refused(e);
  }
  return 0;
}
