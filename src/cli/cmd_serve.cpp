// teach serve: the HTTP API and the timeline web app (teach/serve/service.h) on cpp-httplib.
#include <malloc.h>

#include <iostream>

#include "cli/commands.h"
#include "teach/serve/server.h"
#include "teach/teach.hpp"

namespace teach::cli {

Command register_serve(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "serve",
      "Serve the generator over HTTP (POST /v1/generate, /v1/sessions, GET /v1/models, /metrics) with a "
      "timeline web app at /: teach serve --port 8080");
  struct Opts {
    serve::ServeConfig cfg;
    std::vector<std::string> models;
    std::string text_model;
  };
  auto o = std::make_shared<Opts>();
  auto& c = o->cfg;
  sub->add_option("--host", c.host, "Address to bind (anything but loopback needs --token)")->capture_default_str();
  sub->add_option("--port", c.port, "Port (0: any free port, printed at start)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  sub->add_option("--model,-m", o->models,
                  "Model file to serve, as FILE or LABEL=FILE (repeatable; default: the shipped teach, independent "
                  "and joint models; the first is the default of requests)");
  sub->add_option("--workers", c.workers, "Generations at once")->check(CLI::Range(1, 64))->capture_default_str();
  sub->add_option("--queue", c.queue, "Requests that may wait for a worker; more get 503 with Retry-After")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  sub->add_option("--threads", c.threads_per_worker, "Threads per generation (0: hardware threads / workers)")
      ->check(CLI::Range(0, 256));
  sub->add_option("--token", c.token, "Require 'Authorization: Bearer TOKEN' on /v1/* and /metrics");
  sub->add_option("--cors", c.cors_origin, "Allow this origin to call the API from a browser (no CORS otherwise)");
  sub->add_option("--max-body", c.limits.body_bytes, "Largest request body in bytes")
      ->check(CLI::Range(size_t(256), size_t(64) << 20))
      ->capture_default_str();
  sub->add_option("--max-actions", c.limits.max_actions, "Actions per request")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  sub->add_option("--max-seconds", c.limits.max_action_seconds, "Seconds per action")
      ->check(CLI::Range(0.5, 3600.0))
      ->capture_default_str();
  sub->add_option("--max-total-seconds", c.limits.max_total_seconds, "Seconds of all actions of a request")
      ->check(CLI::Range(0.5, 36000.0))
      ->capture_default_str();
  sub->add_option("--max-samples", c.limits.max_samples, "Samples per request")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->add_option("--deadline", c.limits.deadline_seconds, "Seconds a request may wait for a worker (then 504)")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  sub->add_option("--io-timeout", c.io_timeout_seconds, "Seconds to read a request or write a response")
      ->check(CLI::Range(0.1, 600.0))
      ->capture_default_str();
  sub->add_option("--max-sessions", c.sessions.max_sessions,
                  "Live sessions open at once (POST /v1/sessions); more get 429")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  sub->add_option("--session-idle", c.sessions.idle_seconds, "Seconds a session may stay unused before it is dropped")
      ->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  sub->add_option("--session-actions", c.sessions.max_actions, "Actions per session")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--session-seconds", c.sessions.max_seconds, "Seconds of motion per session")
      ->check(CLI::Range(1.0, 360000.0))
      ->capture_default_str();
  add_text_encoder_option(sub, &o->text_model);
  return {sub, [o] {
            configure_process();
            // glibc gives threads their own heaps (arenas, up to 8 per core) and configure_process
            // lets each keep its peak; requests land on any of the connection threads, so the
            // number of arenas in use, and RSS, would creep up for thousands of requests. A few
            // arenas suffice: the connection threads only copy bytes.
            mallopt(M_ARENA_MAX, o->cfg.workers + 1);
            // configure_process also keeps freed memory in the heap (a generation reuses it);
            // a server that has gone idle gives it back.
            o->cfg.on_idle = [] { malloc_trim(0); };
            std::vector<serve::ServedModel> models;
            std::vector<std::string> specs = o->models;
            if (specs.empty())
              for (const auto& name : method_names())
                specs.push_back(name + "=" + shipped_model_path(method_named(name)).string());
            LoadOptions lo;
            lo.text_encoder_dir = o->text_model;
            for (const auto& s : specs) {
              const auto eq = s.find('=');
              const std::string file = eq == std::string::npos ? s : s.substr(eq + 1);
              Model m = Model::load(file, lo);
              const std::string label = eq == std::string::npos ? std::string(to_string(m.method())) : s.substr(0, eq);
              for (const auto& x : models)
                if (x.label == label) throw Error("serve: two models are labelled '" + label + "' (use LABEL=FILE)");
              models.push_back({label, std::move(m)});
            }
            serve::Service service(o->cfg, std::move(models));
            return serve::run_server(service);
          }};
}

}  // namespace teach::cli
