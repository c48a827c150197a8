// teach serve's live sessions (POST /v1/sessions): a bounded table of teach::Session by an
// unguessable id, each used by one request at a time, dropped after an idle time. The service
// (service.cpp) routes to it; the generation itself runs on the service's workers.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "teach/teach.hpp"

namespace teach::serve {

struct SessionConfig {
  int max_sessions = 64;      // open at once; more get 429
  double idle_seconds = 300;  // a session unused this long is dropped
  int max_actions = 256;      // per session
  double max_seconds = 600;   // of motion per session
};

struct LiveSession {
  LiveSession(std::string m, Session s) : model(std::move(m)), session(std::move(s)) {}
  const std::string model;  // the served model's label
  Session session;
  std::mutex busy;  // held by the request that uses it
  std::chrono::steady_clock::time_point used = std::chrono::steady_clock::now();
};

class SessionTable {
 public:
  explicit SessionTable(SessionConfig cfg) : cfg_(cfg) {}
  // A new id for the session; throws ApiError 429 when max_sessions are open (after dropping the idle).
  std::string open(const std::string& model, Session session);
  // The session, or ApiError 404 (never opened, deleted or expired).
  std::shared_ptr<LiveSession> get(const std::string& id);
  void close(const std::string& id);  // 404 when unknown
  int open_count();
  const SessionConfig& config() const { return cfg_; }
  // Prometheus lines: open sessions, opened, expired.
  std::string metrics_text();

 private:
  void expire(std::chrono::steady_clock::time_point now);  // lock held

  SessionConfig cfg_;
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<LiveSession>> live_;
  uint64_t opened_ = 0, expired_ = 0;
};

}  // namespace teach::serve
