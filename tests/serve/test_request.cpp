#include "teach/formats/request.h"
#include "teach/serve/service.h"
#include "teach/teach.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

using teach::formats::ApiError;
using teach::formats::format_from_accept;
using teach::formats::Limits;
using teach::formats::parse_generate_request;
using teach::formats::ServedFormat;

namespace {

// What a server of three formats answers with (teach serve passes the format registry's).
const std::vector<ServedFormat> kServed = {
    {"npz", "application/octet-stream"}, {"glb", "model/gltf-binary"}, {"html", "text/html; charset=utf-8"}};

ApiError refusal(const std::string& body, const Limits& limits = {}) {
  try {
    parse_generate_request(body, limits, kServed);
  } catch (const ApiError& e) {
    EXPECT_EQ(e.message.find('\n'), std::string::npos) << e.message;
    return e;
  }
  ADD_FAILURE() << "accepted: " << body;
  return {0, "", ""};
}

}  // namespace

TEST(ServeRequest, ReadsEveryField) {
  const auto r = parse_generate_request(
      R"({"model": "joint", "actions": [{"text": "walk", "seconds": 2}, {"text": "sit down", "seconds": 1.5}],
          "seed": 9007199254740992, "samples": 3, "slerp": 0, "align": "none", "mean": true, "ground": false,
          "format": "glb"})",
      {}, kServed);
  EXPECT_EQ(r.model, "joint");
  ASSERT_EQ(r.actions.size(), 2u);
  EXPECT_EQ(r.actions[1].first, "sit down");
  EXPECT_EQ(r.actions[1].second, 1.5);
  EXPECT_EQ(r.seed, uint64_t(1) << 53);
  EXPECT_EQ(r.samples, 3);
  EXPECT_EQ(r.slerp, 0);
  EXPECT_EQ(r.align, teach::Align::none);
  EXPECT_TRUE(r.mean);
  EXPECT_FALSE(r.ground);
  EXPECT_EQ(r.format, "glb");
  const auto d = parse_generate_request(R"({"actions": [{"text": "walk", "seconds": 2}], "slerp": null, "seed": 4.0})",
                                        {}, kServed);
  EXPECT_EQ(d.model, "");
  EXPECT_TRUE(d.ground);  // grounding is on unless asked off
  EXPECT_FALSE(d.slerp.has_value());
  EXPECT_EQ(d.seed, 4u);
  EXPECT_EQ(d.samples, 1);
  EXPECT_FALSE(d.format.has_value());
}

TEST(ServeRequest, RefusesWithTheStatusAndTheAction) {
  EXPECT_EQ(refusal("{").code, "invalid_json");
  EXPECT_EQ(refusal("[]").code, "invalid_request");
  const auto e = refusal(R"({"actions": [{"text": "walk", "seconds": 2}, {"text": "", "seconds": 2}]})");
  EXPECT_EQ(e.status, 400);
  EXPECT_EQ(e.action, 1);
  EXPECT_EQ(e.message, "actions[1].text is empty");
  EXPECT_EQ(refusal(R"({"actions": [{"text": "walk", "seconds": 2}], "seed": 2.5})").message,
            "'seed' must be a whole number");
  EXPECT_EQ(refusal(R"({"actions": [{"text": "walk", "seconds": 2}], "samples": 5})").message,
            "'samples' must be 1..4");
  EXPECT_EQ(refusal(R"({"actions": [{"text": "walk", "seconds": 2}], "colour": 1})").message, "unknown field 'colour'");
  EXPECT_EQ(refusal(R"({"actions": [{"text": "walk", "seconds": 2}], "format": "mp4"})").message,
            "unknown format 'mp4' (known: json, npz, glb, html)");
  Limits small;
  small.max_total_seconds = 5;
  small.body_bytes = 200;
  EXPECT_EQ(refusal(R"({"actions": [{"text": "walk", "seconds": 3}, {"text": "run", "seconds": 3}]})", small).message,
            "the actions last 6 s, over the limit of 5 s");
  EXPECT_EQ(refusal(std::string(300, ' '), small).status, 413);
}

TEST(ServeRequest, AcceptHeader) {
  EXPECT_EQ(format_from_accept("", kServed), "json");
  EXPECT_EQ(format_from_accept("*/*", kServed), "json");
  EXPECT_EQ(format_from_accept("text/plain, model/gltf-binary;q=0.9", kServed), "glb");
  EXPECT_EQ(format_from_accept("text/html", kServed), "html");
  try {
    format_from_accept("image/png", kServed);
    ADD_FAILURE();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status, 406);
  }
}

TEST(ServeService, OnIdleAlsoFollowsTheLastRequestOfABurst) {
  // Three requests back to back: the first leaves the pool idle and calls on_idle at once; the
  // others finish within the second, so their call is deferred until the second is over, and
  // then made (the service is still idle): a call follows the burst's last request.
  teach::serve::ServeConfig cfg;
  std::mutex mu;
  std::vector<std::chrono::steady_clock::time_point> calls;
  cfg.on_idle = [&] {
    std::lock_guard g(mu);
    calls.push_back(std::chrono::steady_clock::now());
  };
  std::vector<teach::serve::ServedModel> models;
  models.push_back({"teach", teach::Model::load(teach::default_model_path())});
  teach::serve::Service service(cfg, std::move(models));
  const teach::serve::HttpRequest req{"POST",
                                      "/v1/generate",
                                      R"({"actions": [{"text": "walk", "seconds": 1}]})",
                                      {{"content-type", "application/json"}}};
  std::chrono::steady_clock::time_point last_started;
  for (int i = 0; i < 3; ++i) {
    last_started = std::chrono::steady_clock::now();
    ASSERT_EQ(service.handle(req).status, 200);
  }
  auto latest = [&] {
    std::lock_guard g(mu);
    return calls.empty() ? std::chrono::steady_clock::time_point{} : calls.back();
  };
  auto count = [&] {
    std::lock_guard g(mu);
    return calls.size();
  };
  // Wait for the deferred call itself: under load the first call's hook can run (and stamp its
  // time) after the third request started.
  for (int k = 0; k < 30 && (count() < 2 || latest() < last_started); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_GT(latest(), last_started);
  std::lock_guard g(mu);
  EXPECT_GE(calls.size(), 2u);
  // The service spaces its decisions by a second; the stamps are taken inside the hook, a
  // scheduling delay after the decision, hence the margin.
  for (size_t k = 1; k < calls.size(); ++k) EXPECT_GE(calls[k] - calls[k - 1], std::chrono::milliseconds(900));
}
