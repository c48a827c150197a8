// teach serve's transport: cpp-httplib (Debian libcpp-httplib-dev) in the teach_serve plugin.
// Everything about what a request means is in teach::serve::Service; this file maps HTTP onto it,
// sets the timeouts and body limit, logs one line per request and stops on SIGTERM/SIGINT.
#include <httplib.h>
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "teach/core/error.h"
#include "teach/serve/server.h"

namespace teach::serve {
namespace {

// Per connection thread: when the request being answered arrived, and its number of actions.
thread_local std::chrono::steady_clock::time_point t_start;
thread_local int t_actions = 0;

const char* reason(int status) {
  switch (status) {
    case 400:
      return "bad_request";
    case 408:
      return "request_timeout";
    case 413:
      return "body_too_large";
    case 414:
      return "uri_too_long";
    default:
      return status >= 500 ? "internal" : "error";
  }
}

int run(Service& service) {
  const ServeConfig& cfg = service.config();
  // The signals go to a waiting thread (sigwait), not to whichever thread they hit: blocked
  // here, before any thread starts, so that every thread inherits the mask.
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);

  httplib::Server svr;
  const int threads = service.connection_threads();
  svr.new_task_queue = [threads] { return new httplib::ThreadPool(size_t(threads)); };
  const auto io_us = int64_t(cfg.io_timeout_seconds * 1e6);
  svr.set_read_timeout(time_t(io_us / 1000000), time_t(io_us % 1000000));
  svr.set_write_timeout(time_t(io_us / 1000000), time_t(io_us % 1000000));
  svr.set_keep_alive_timeout(5);
  svr.set_payload_max_length(cfg.limits.body_bytes);

  auto handler = [&service](const httplib::Request& req, httplib::Response& res) {
    HttpRequest r;
    r.method = req.method;
    r.path = req.path;
    r.body = req.body;
    for (const auto& [k, v] : req.headers) {
      std::string name = k;
      std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return char(std::tolower(c)); });
      r.headers.emplace(std::move(name), v);
    }
    const HttpResponse out = service.handle(r);
    t_actions = out.actions;
    res.status = out.status;
    for (const auto& [k, v] : out.headers) res.set_header(k, v);
    if (!out.content_type.empty()) res.set_content(out.body, out.content_type.c_str());
  };
  // Every method and path reaches the Service, which routes and answers 404/405 itself.
  svr.Get(".*", handler);
  svr.Post(".*", handler);
  svr.Put(".*", handler);
  svr.Patch(".*", handler);
  svr.Delete(".*", handler);
  svr.Options(".*", handler);
  svr.set_pre_routing_handler([](const httplib::Request&, httplib::Response&) {
    t_start = std::chrono::steady_clock::now();
    t_actions = 0;
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // Errors httplib answers itself (a body over the limit, a malformed request line) get the
  // API's JSON error too.
  svr.set_error_handler([&service](const httplib::Request&, httplib::Response& res) {
    if (!res.body.empty()) return;
    const HttpResponse e = service.error_response(
        {res.status, reason(res.status),
         res.status == 413
             ? "the body is over the limit of " + std::to_string(service.config().limits.body_bytes) + " bytes"
             : "the request could not be read (HTTP " + std::to_string(res.status) + ")"});
    for (const auto& [k, v] : e.headers) res.set_header(k, v);
    res.set_content(e.body, e.content_type.c_str());
  });
  std::mutex log_mu;
  svr.set_logger([&service, &log_mu](const httplib::Request& req, const httplib::Response& res) {
    const auto now = std::chrono::steady_clock::now();
    const double s = t_start.time_since_epoch().count() ? std::chrono::duration<double>(now - t_start).count() : 0;
    service.observe(res.status, s);
    std::lock_guard lock(log_mu);
    std::fprintf(stderr, "serve: %s %s %d %.1f ms %d actions\n", req.method.c_str(), req.path.c_str(), res.status,
                 s * 1000, t_actions);
    t_start = {};
  });

  int port = cfg.port;
  if (port == 0) {
    port = svr.bind_to_any_port(cfg.host);
    if (port < 0) throw Error("serve: cannot bind " + cfg.host + " (any port)");
  } else if (!svr.bind_to_port(cfg.host, port)) {
    throw Error("serve: cannot bind " + cfg.host + ":" + std::to_string(port) + " (in use, or not an address here)");
  }
  std::fprintf(stderr, "serve: listening on http://%s:%d (%d workers, queue %d%s)\n",
               cfg.host.find(':') != std::string::npos ? ("[" + cfg.host + "]").c_str() : cfg.host.c_str(), port,
               cfg.workers, cfg.queue, cfg.token.empty() ? "" : ", token required");
  std::fflush(stderr);
  std::thread listener([&svr] { svr.listen_after_bind(); });
  int sig = 0;
  sigwait(&stop, &sig);
  std::fprintf(stderr, "serve: %s: finishing the requests in flight\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
  svr.stop();  // closes the listening socket; the pool finishes its requests before listen returns
  listener.join();
  std::fprintf(stderr, "serve: stopped\n");
  return 0;
}

constexpr ServeBackend kBackend = {&run};

}  // namespace
}  // namespace teach::serve

extern "C" __attribute__((visibility("default"))) const teach::serve::ServeBackend* teach_serve_backend_v1() {
  return &teach::serve::kBackend;
}
