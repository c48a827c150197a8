// teach serve's request handling, independent of the HTTP library: routing, the token check,
// CORS, admission (a fixed number of generation workers behind a bounded queue), deadlines,
// responses in each format, metrics. The transport (src/plugins/serve/server_httplib.cpp)
// turns HTTP into HttpRequest and back; tests call handle() directly too.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "teach/formats/request.h"
#include "teach/serve/metrics.h"
#include "teach/serve/sessions.h"
#include "teach/teach.hpp"

namespace teach::serve {

struct HttpRequest {
  std::string method, path, body;
  std::map<std::string, std::string> headers;  // names lower-case
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json", body;
  std::vector<std::pair<std::string, std::string>> headers;
  int actions = 0;  // for the request log
};

struct ServeConfig {
  std::string host = "127.0.0.1";
  int port = 8080;
  int workers = 2;                 // generations at once
  int queue = 16;                  // requests waiting for a worker; more get 503
  int threads_per_worker = 0;      // 0: hardware threads / workers
  std::string token;               // required to bind anything but loopback
  std::string cors_origin;         // empty: no CORS headers
  double io_timeout_seconds = 10;  // reading a request, writing a response
  formats::Limits limits;
  SessionConfig sessions;
  // Called by the worker that leaves every worker idle and the queue empty, at most once a
  // second; a call that comes too soon is made when the second is over if the service is still
  // idle (teach serve returns freed heap memory to the system there). Exceptions are dropped.
  std::function<void()> on_idle;
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& host);

struct ServedModel {
  std::string label;
  Model model;
};

class Service {
 public:
  Service(ServeConfig cfg, std::vector<ServedModel> models);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;
  // Thread-safe; never throws (a bug becomes a 500 with a JSON error).
  HttpResponse handle(const HttpRequest& req);
  // A JSON error response, with the CORS header when configured.
  HttpResponse error_response(const formats::ApiError& e) const;
  // Every response the transport sends, for /metrics.
  void observe(int status, double seconds) { metrics_.observe(status, seconds); }
  const ServeConfig& config() const { return cfg_; }
  // The transport's connection threads: every worker and queue place, plus a few so that
  // /healthz and /metrics answer while all of those are taken.
  int connection_threads() const { return cfg_.workers + cfg_.queue + 4; }

 private:
  HttpResponse route(const HttpRequest& req);
  HttpResponse generate(const HttpRequest& req);
  HttpResponse explain(const HttpRequest& req);
  // /v1/sessions and /v1/sessions/{id}[/actions|/finish] (sessions.h).
  HttpResponse sessions(const HttpRequest& req);
  HttpResponse open_session(const HttpRequest& req);
  // A request's generation options, with this server's threads per generation.
  GenerateOptions options_of(const formats::GenerateRequest& g) const;
  // A motion (or part of one) as JSON {head..., "joints", "rotations", "translation"} or in a served format.
  static HttpResponse motion_response(const Motion& m, const std::string& format, nlohmann::json head);
  HttpResponse models() const;
  const ServedModel& model_named(const std::string& label) const;
  void finish(HttpResponse& r) const;

  // The generation workers: a fixed pool of threads (so that the inference core's per-thread
  // workspaces and OpenMP teams exist `workers` times, whatever the number of connections)
  // behind a queue of at most `queue` jobs. run() waits for its job; a job still queued
  // deadline_seconds after run() was called is dropped (504).
  struct Job;
  void run(const std::function<void()>& work);
  void work_loop();
  // on_idle when no job runs or waits (lock held; released around the call).
  void went_idle(std::unique_lock<std::mutex>& lock);
  static constexpr std::chrono::seconds kIdleInterval{1};

  ServeConfig cfg_;
  std::vector<ServedModel> models_;
  Metrics metrics_;
  SessionTable sessions_;
  std::mutex mu_;
  std::condition_variable wake_;  // workers: a job arrived, or the service is stopping
  std::deque<std::shared_ptr<Job>> queue_;
  int busy_ = 0;
  std::chrono::steady_clock::time_point last_idle_{};
  bool idle_pending_ = false;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
  std::string app_html_;  // the web app, made once
};

}  // namespace teach::serve
