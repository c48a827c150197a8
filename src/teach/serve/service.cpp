#include "teach/serve/service.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <optional>
#include <thread>

#include "teach/core/error.h"
#include "teach/serve/web_app.h"

namespace teach::serve {

namespace {

// The formats the server sends besides JSON: every one the registry writes in memory (read per
// request, so that a format registered while it runs is served).
std::vector<formats::ServedFormat> served_formats() {
  std::vector<formats::ServedFormat> out;
  for (const auto& f : format_infos())
    if (f.in_memory) out.push_back({f.name, f.content_type});
  return out;
}

// Compares without an early exit, so that the time taken says nothing about where a guess
// first differs (only about the length, which is not the secret).
bool same_secret(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i) diff |= uint8_t(a[i] ^ (b.empty() ? 0 : b[i % b.size()]));
  return diff == 0;
}

std::string header(const HttpRequest& r, const std::string& name) {
  const auto it = r.headers.find(name);
  return it == r.headers.end() ? "" : it->second;
}

HttpResponse json_response(const nlohmann::json& j, int status = 200) {
  HttpResponse r;
  r.status = status;
  r.body = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  return r;
}

// Nested arrays of floats written straight into the body: a JSON DOM of a long motion would
// cost tens of bytes per number.
void put_number(std::string& s, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, float(v));
  s.append(buf, r.ptr);
}

// v[t * per + ...] as one array per frame, split into arrays of `inner` when inner < per.
void put_frames(std::string& s, const std::vector<double>& v, int64_t frames, size_t per, size_t inner) {
  const bool nested = inner < per;
  s += '[';
  for (int64_t t = 0; t < frames; ++t) {
    s += t ? ",[" : "[";
    for (size_t g = 0; g < per / inner; ++g) {
      if (nested) s += g ? ",[" : "[";
      for (size_t k = 0; k < inner; ++k) {
        if (k) s += ',';
        put_number(s, v[size_t(t) * per + g * inner + k]);
      }
      if (nested) s += ']';
    }
    s += ']';
  }
  s += ']';
}

}  // namespace

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

struct Service::Job {
  std::function<void()> work;
  std::condition_variable done_cv;
  enum class State { queued, running, done } state = State::queued;
  std::exception_ptr error;
};

Service::Service(ServeConfig cfg, std::vector<ServedModel> models)
    : cfg_(std::move(cfg)), models_(std::move(models)), sessions_(cfg_.sessions) {
  if (models_.empty()) throw Error("serve: no model to serve");
  if (cfg_.workers < 1 || cfg_.queue < 0) throw Error("serve: --workers must be >= 1 and --queue >= 0");
  if (!is_loopback(cfg_.host) && cfg_.token.empty())
    throw Error("serve: binding " + cfg_.host + " (not loopback) needs --token, so that only its holders can call it");
  if (cfg_.threads_per_worker <= 0)
    cfg_.threads_per_worker = std::max(1, int(std::thread::hardware_concurrency()) / cfg_.workers);
  nlohmann::json init = {{"limits", cfg_.limits.to_json()}, {"models", nlohmann::json::array()}};
  for (const auto& m : models_) {
    nlohmann::json texts = nlohmann::json::array();
    for (const auto& v : m.model.vocabulary()) texts.push_back(v.text);
    init["models"].push_back({{"label", m.label}, {"vocabulary", texts}});
  }
  app_html_ = web_app_html(init);
  for (int i = 0; i < cfg_.workers; ++i) workers_.emplace_back([this] { work_loop(); });
}

Service::~Service() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

void Service::went_idle(std::unique_lock<std::mutex>& lock) {
  if (!cfg_.on_idle) return;
  if (busy_ > 0 || !queue_.empty()) {
    idle_pending_ = false;  // the worker that finishes last decides again
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - last_idle_ < kIdleInterval) {
    idle_pending_ = true;  // a waiting worker calls it when the interval is over
    return;
  }
  last_idle_ = now;
  idle_pending_ = false;
  lock.unlock();
  try {
    cfg_.on_idle();
  } catch (...) {  // a hook's failure must not take a worker down
  }
  lock.lock();
}

void Service::work_loop() {
  std::unique_lock lock(mu_);
  while (true) {
    const auto ready = [&] { return stopping_ || !queue_.empty(); };
    if (idle_pending_) {
      if (!wake_.wait_until(lock, last_idle_ + kIdleInterval, ready)) {
        if (idle_pending_) went_idle(lock);  // the deferred call, unless another worker made it
        continue;
      }
    } else {
      wake_.wait(lock, ready);
    }
    if (queue_.empty()) return;  // stopping, and nothing left to do
    auto job = queue_.front();
    queue_.pop_front();
    job->state = Job::State::running;
    ++busy_;
    lock.unlock();
    try {
      job->work();
    } catch (...) {
      job->error = std::current_exception();
    }
    lock.lock();
    --busy_;
    job->state = Job::State::done;
    job->done_cv.notify_all();
    went_idle(lock);
  }
}

void Service::run(const std::function<void()>& work) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(cfg_.limits.deadline_seconds * 1000));
  auto job = std::make_shared<Job>();
  job->work = work;
  std::unique_lock lock(mu_);
  // Jobs that will wait: those queued beyond the workers that are idle now.
  const int idle = cfg_.workers - busy_;
  if (int(queue_.size()) - idle >= cfg_.queue)
    throw formats::ApiError{503, "overloaded",
                            "all " + std::to_string(cfg_.workers) + " workers are busy and the queue of " +
                                std::to_string(cfg_.queue) + " is full; retry shortly"};
  queue_.push_back(job);
  wake_.notify_one();
  if (!job->done_cv.wait_until(lock, deadline, [&] { return job->state != Job::State::queued; })) {
    queue_.erase(std::find(queue_.begin(), queue_.end(), job));
    throw formats::ApiError{
        504, "deadline_exceeded",
        "no worker was free within the deadline of " + std::to_string(int(cfg_.limits.deadline_seconds)) + " s"};
  }
  // Started: it finishes (its work refers to the caller's locals).
  job->done_cv.wait(lock, [&] { return job->state == Job::State::done; });
  if (job->error) std::rethrow_exception(job->error);
}

const ServedModel& Service::model_named(const std::string& label) const {
  if (label.empty()) return models_.front();
  for (const auto& m : models_)
    if (m.label == label) return m;
  std::string known;
  for (const auto& m : models_) known += (known.empty() ? "" : ", ") + m.label;
  throw formats::ApiError{404, "unknown_model",
                          "no model '" + printable(label, 60) + "' (this server has: " + known + ")"};
}

void Service::finish(HttpResponse& r) const {
  if (!cfg_.cors_origin.empty()) {
    r.headers.emplace_back("Access-Control-Allow-Origin", cfg_.cors_origin);
    r.headers.emplace_back("Vary", "Origin");
  }
  if (r.status == 503) r.headers.emplace_back("Retry-After", "1");
}

HttpResponse Service::error_response(const formats::ApiError& e) const {
  HttpResponse r = json_response(e.to_json(), e.status);
  finish(r);
  return r;
}

HttpResponse Service::handle(const HttpRequest& req) {
  try {
    HttpResponse r = route(req);
    finish(r);
    return r;
  } catch (const formats::ApiError& e) {
    return error_response(e);
  } catch (const std::bad_alloc&) {
    return error_response({503, "out_of_memory", "the server ran out of memory for this request"});
  } catch (const std::exception& e) {
    return error_response({500, "internal", std::string("internal error: ") + e.what()});
  }
}

HttpResponse Service::route(const HttpRequest& req) {
  const std::string& p = req.path;
  if (req.method == "OPTIONS" && !cfg_.cors_origin.empty()) {
    HttpResponse r;
    r.status = 204;
    r.content_type.clear();
    r.headers = {{"Access-Control-Allow-Methods", "GET, POST, DELETE, OPTIONS"},
                 {"Access-Control-Allow-Headers", "Content-Type, Authorization, Accept"},
                 {"Access-Control-Max-Age", "600"}};
    return r;
  }
  // The page and the health check are public; the API needs the token when there is one.
  const bool api = p.rfind("/v1/", 0) == 0 || p == "/metrics";
  if (api && !cfg_.token.empty() && !same_secret(header(req, "authorization"), "Bearer " + cfg_.token))
    throw formats::ApiError{401, "unauthorized", "this server needs 'Authorization: Bearer <token>'"};
  struct Route {
    const char* path;
    const char* method;
  };
  static constexpr Route kRoutes[] = {{"/", "GET"},
                                      {"/healthz", "GET"},
                                      {"/metrics", "GET"},
                                      {"/v1/models", "GET"},
                                      {"/v1/openapi.json", "GET"},
                                      {"/v1/generate", "POST"},
                                      {"/v1/explain", "POST"},
                                      {"/v1/sessions", "POST"}};
  if (p.rfind("/v1/sessions/", 0) == 0) return sessions(req);
  const Route* found = nullptr;
  for (const auto& r : kRoutes)
    if (p == r.path) found = &r;
  if (!found) throw formats::ApiError{404, "not_found", "no endpoint " + printable(p, 80) + " (see /v1/openapi.json)"};
  const bool head = req.method == "HEAD" && std::string(found->method) == "GET";
  if (req.method != found->method && !head)
    throw formats::ApiError{405, "method_not_allowed",
                            p + " takes " + found->method + ", not " + printable(req.method, 20)};
  if (p == "/") {
    HttpResponse r;
    r.content_type = "text/html; charset=utf-8";
    r.body = app_html_;
    return r;
  }
  if (p == "/healthz") return json_response({{"status", "ok"}});
  if (p == "/metrics") {
    HttpResponse r;
    r.content_type = "text/plain; version=0.0.4";
    {
      std::lock_guard lock(mu_);
      r.body = metrics_.text(int(queue_.size()), busy_);
    }
    r.body += sessions_.metrics_text();
    return r;
  }
  if (p == "/v1/models") return models();
  if (p == "/v1/openapi.json") {
    HttpResponse r;
    r.body = kOpenApiJson;
    return r;
  }
  if (p == "/v1/explain") return explain(req);
  if (p == "/v1/sessions") return open_session(req);
  return generate(req);
}

HttpResponse Service::models() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& m : models_) {
    nlohmann::json vocab = nlohmann::json::array();
    for (const auto& v : m.model.vocabulary())
      vocab.push_back({{"text", v.text}, {"pairs", v.pairs}, {"seconds", v.seconds}});
    list.push_back({{"label", m.label},
                    {"method", to_string(m.model.method())},
                    {"fps", m.model.fps()},
                    {"past_frames", m.model.past_frames()},
                    {"default_slerp", m.model.default_slerp_window()},
                    {"max_action_frames", m.model.max_action_frames()},
                    {"max_total_frames", m.model.max_total_frames()},
                    {"vocabulary", vocab}});
  }
  nlohmann::json formats = nlohmann::json::array();
  formats.push_back({{"format", formats::kJsonFormat}, {"content_type", "application/json"}});
  for (const auto& f : served_formats()) formats.push_back({{"format", f.name}, {"content_type", f.content_type}});
  return json_response({{"models", list}, {"limits", cfg_.limits.to_json()}, {"formats", formats}});
}

static void require_json_body(const HttpRequest& req) {
  const std::string ct = header(req, "content-type");
  if (!ct.empty() && ct.rfind("application/json", 0) != 0)
    throw formats::ApiError{
        415, "unsupported_media_type",
        "the body must be application/json, not " + printable(ct, 60) + " (curl: -H 'Content-Type: application/json')"};
}

HttpResponse Service::explain(const HttpRequest& req) {
  require_json_body(req);
  const std::vector<std::string> prompts = formats::parse_explain_request(req.body, cfg_.limits);
  const auto& m = model_named(header(req, "x-teach-model"));
  nlohmann::json out = nlohmann::json::array();
  try {
    run([&] {
      for (const auto& r : m.model.explain(prompts, cfg_.threads_per_worker))
        out.push_back(nlohmann::json::parse(json_of(r)));
    });
  } catch (const Error& e) {
    throw formats::ApiError{422, "invalid_prompts", e.what()};
  }
  return json_response({{"model", m.label}, {"prompts", out}});
}

HttpResponse Service::generate(const HttpRequest& req) {
  require_json_body(req);
  const auto offered = served_formats();
  formats::GenerateRequest g = formats::parse_generate_request(req.body, cfg_.limits, offered);
  const std::string format = g.format ? *g.format : formats::format_from_accept(header(req, "accept"), offered);
  const bool json = format == formats::kJsonFormat;
  if (g.samples > 1 && !json)
    throw formats::ApiError{400, "invalid_request",
                            "format " + format + " holds one sample; ask for JSON or samples 1"};
  const auto& served = model_named(g.model);
  const Model& model = served.model;
  std::vector<Action> actions;
  std::vector<std::string> prompts;
  for (size_t i = 0; i < g.actions.size(); ++i) {
    try {
      actions.push_back({g.actions[i].first, teach::seconds_to_frames(g.actions[i].second, "", model.fps())});
    } catch (const Error& e) {
      throw formats::ApiError{422, "invalid_action", "actions[" + std::to_string(i) + "]: " + e.what(), int(i)};
    }
    prompts.push_back(g.actions[i].first);
  }
  GenerateOptions opt = options_of(g);
  try {
    model.validate(actions, opt);
  } catch (const Error& e) {
    throw formats::ApiError{422, "invalid_actions", e.what()};
  }
  std::vector<Motion> samples;
  nlohmann::json reports = nlohmann::json::array();
  run([&] {
    for (int k = 0; k < g.samples; ++k) {
      opt.seed = g.seed + uint64_t(k);
      samples.push_back(model.generate(actions, opt));
    }
    if (json && !model.vocabulary().empty())
      for (const auto& rep : model.explain(prompts, cfg_.threads_per_worker))
        reports.push_back(nlohmann::json::parse(json_of(rep)));
  });
  const Motion& m = samples.front();
  if (!json) {
    HttpResponse r = motion_response(m, format, {});
    r.actions = int(actions.size());
    return r;
  }
  HttpResponse r;
  r.actions = int(actions.size());
  r.content_type = "application/json";
  nlohmann::json head = {{"model", served.label}, {"method", to_string(model.method())},
                         {"fps", m.fps},          {"frames", m.frames},
                         {"texts", m.texts},      {"lengths", m.lengths},
                         {"seed", g.seed},        {"prompts", reports}};
  std::string& s = r.body;
  s = head.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  s.pop_back();  // the closing brace: the samples follow
  s += ",\"samples\":[";
  for (size_t k = 0; k < samples.size(); ++k) {
    const Motion& x = samples[k];
    if (k) s += ',';
    s += "{\"seed\":" + std::to_string(g.seed + k) + ",\"joints\":";
    put_frames(s, x.joints, x.frames, 22 * 3, 3);
    s += ",\"rotations\":";
    put_frames(s, x.rots, x.frames, 22 * 9, 9);
    s += ",\"translation\":";
    put_frames(s, x.transl, x.frames, 3, 3);
    s += '}';
  }
  s += "]}\n";
  return r;
}

GenerateOptions Service::options_of(const formats::GenerateRequest& g) const {
  GenerateOptions opt;
  opt.slerp_window = g.slerp ? *g.slerp : -1;
  opt.align = g.align, opt.mean = g.mean, opt.ground = g.ground, opt.seed = g.seed;
  opt.threads = cfg_.threads_per_worker;
  return opt;
}

HttpResponse Service::motion_response(const Motion& m, const std::string& format, nlohmann::json head) {
  HttpResponse r;
  if (format != formats::kJsonFormat) {
    // Every format the registry writes in memory (io/format_registry.h).
    for (const auto& f : format_infos())
      if (f.name == format)
        r.content_type = f.content_type,
        r.headers.emplace_back("Content-Disposition", "attachment; filename=\"teach" + f.suffix + "\"");
    if (m.frames == 0)
      throw formats::ApiError{409, "no_frames", "no frames to send in " + format + " yet; ask for JSON"};
    r.body = motion_bytes(m, format);
    for (const auto& [k, v] : head.items())
      if (v.is_number_integer()) r.headers.emplace_back("X-Teach-" + k, std::to_string(v.get<int64_t>()));
    return r;
  }
  head["fps"] = m.fps, head["frames"] = m.frames, head["texts"] = m.texts, head["lengths"] = m.lengths;
  std::string& s = r.body;
  s = head.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  s.pop_back();  // the closing brace: the arrays follow
  s += ",\"joints\":";
  put_frames(s, m.joints, m.frames, 22 * 3, 3);
  s += ",\"rotations\":";
  put_frames(s, m.rots, m.frames, 22 * 9, 9);
  s += ",\"translation\":";
  put_frames(s, m.transl, m.frames, 3, 3);
  s += "}\n";
  return r;
}

HttpResponse Service::open_session(const HttpRequest& req) {
  require_json_body(req);
  const auto g =
      formats::parse_generate_request(req.body, cfg_.limits, served_formats(), formats::RequestUse::open_session);
  const auto& served = model_named(g.model);
  const GenerateOptions opt = options_of(g);
  SessionLimits limits;
  limits.max_actions = cfg_.sessions.max_actions;
  limits.max_frames = std::max<int64_t>(1, int64_t(cfg_.sessions.max_seconds * served.model.fps()));
  std::optional<Session> session;
  try {
    session.emplace(served.model.session(opt, limits));
  } catch (const Error& e) {
    throw formats::ApiError{422, "invalid_session", e.what()};
  }
  const int64_t held = session->held_back();
  const std::string id = sessions_.open(served.label, std::move(*session));
  return json_response({{"id", id},
                        {"model", served.label},
                        {"method", to_string(served.model.method())},
                        {"fps", served.model.fps()},
                        {"held_back", held},
                        {"max_actions", limits.max_actions},
                        {"max_frames", limits.max_frames},
                        {"idle_seconds", cfg_.sessions.idle_seconds}},
                       201);
}

HttpResponse Service::sessions(const HttpRequest& req) {
  // /v1/sessions/{id}, /v1/sessions/{id}/actions, /v1/sessions/{id}/finish
  const std::string rest = req.path.substr(std::string("/v1/sessions/").size());
  const auto slash = rest.find('/');
  const std::string id = rest.substr(0, slash), tail = slash == std::string::npos ? "" : rest.substr(slash);
  const char* want = tail.empty()                              ? (req.method == "DELETE" ? "DELETE" : "GET")
                     : tail == "/actions" || tail == "/finish" ? "POST"
                                                               : nullptr;
  if (!want || id.empty())
    throw formats::ApiError{404, "not_found", "no endpoint " + printable(req.path, 80) + " (see /v1/openapi.json)"};
  const bool head = req.method == "HEAD" && std::string(want) == "GET";
  if (req.method != want && !head)
    throw formats::ApiError{405, "method_not_allowed",
                            "/v1/sessions/{id}" + tail + " takes " + (tail.empty() ? "GET or DELETE" : "POST") +
                                ", not " + printable(req.method, 20)};
  if (req.method == "DELETE") {
    sessions_.close(id);
    return json_response({{"deleted", id}});
  }
  const auto live = sessions_.get(id);
  std::unique_lock busy(live->busy, std::try_to_lock);
  if (!busy)
    throw formats::ApiError{409, "session_busy", "session " + id + " is answering another request; send one at a time"};
  live->used = std::chrono::steady_clock::now();
  const auto& served = model_named(live->model);
  Session& s = live->session;
  const auto offered = served_formats();
  std::string format = formats::format_from_accept(header(req, "accept"), offered);
  Motion part;
  const int64_t first = s.frames();
  if (tail.empty()) {  // GET: every frame returned so far
    if (!req.body.empty()) throw formats::ApiError{400, "invalid_request", "GET /v1/sessions/{id} takes no body"};
    part = s.motion();
    return motion_response(
        part, format,
        {{"id", id}, {"actions", s.actions()}, {"pending_frames", s.pending_frames()}, {"finished", s.finished()}});
  }
  if (tail == "/actions") {
    require_json_body(req);
    const auto g = formats::parse_generate_request(req.body, cfg_.limits, offered, formats::RequestUse::append);
    if (g.format) format = *g.format;
    Action action;
    try {
      action = {g.actions[0].first, teach::seconds_to_frames(g.actions[0].second, "", served.model.fps())};
    } catch (const Error& e) {
      throw formats::ApiError{422, "invalid_action", std::string("actions[0]: ") + e.what(), 0};
    }
    std::optional<formats::ApiError> refused;
    run([&] {
      try {
        part = s.append(action);
      } catch (const Error& e) {  // the session's limits, the action's length: nothing was appended
        refused.emplace(422, "invalid_action", e.what(), 0);
      }
    });
    if (refused) throw *refused;
  } else {
    if (!req.body.empty() && req.body != "{}")
      throw formats::ApiError{400, "invalid_request", "finish takes no body (or {})"};
    std::optional<formats::ApiError> refused;
    run([&] {
      try {
        part = s.finish();
      } catch (const Error& e) {
        refused.emplace(409, "session_finished", e.what());
      }
    });
    if (refused) throw *refused;
  }
  HttpResponse r = motion_response(part, format,
                                   {{"id", id},
                                    {"first_frame", first},
                                    {"actions", s.actions()},
                                    {"pending_frames", s.pending_frames()},
                                    {"finished", s.finished()}});
  r.actions = tail == "/actions" ? 1 : 0;
  return r;
}

}  // namespace teach::serve
