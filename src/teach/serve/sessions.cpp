#include "teach/serve/sessions.h"

#include <cstdio>
#include <random>

#include "teach/core/error.h"
#include "teach/formats/request.h"

namespace teach::serve {
namespace {

// 128 random bits as hex: ids cannot be guessed from one another.
std::string new_id() {
  static std::mutex mu;
  static std::random_device rd;
  std::lock_guard lock(mu);
  char s[33];
  for (int i = 0; i < 4; ++i) std::snprintf(s + 8 * i, 9, "%08x", unsigned(rd()));
  return s;
}

}  // namespace

void SessionTable::expire(std::chrono::steady_clock::time_point now) {
  const auto idle = std::chrono::duration<double>(cfg_.idle_seconds);
  for (auto it = live_.begin(); it != live_.end();) {
    // A session in use is not idle (its request holds `busy`).
    std::unique_lock busy(it->second->busy, std::try_to_lock);
    if (busy && now - it->second->used > idle) {
      busy.unlock();
      it = live_.erase(it);
      ++expired_;
    } else {
      ++it;
    }
  }
}

std::string SessionTable::open(const std::string& model, Session session) {
  std::lock_guard lock(mu_);
  expire(std::chrono::steady_clock::now());
  if (int(live_.size()) >= cfg_.max_sessions)
    throw formats::ApiError{
        429, "too_many_sessions",
        std::to_string(cfg_.max_sessions) +
            " sessions are open, the server's limit: DELETE one, or wait until one has been idle for " +
            std::to_string(int(cfg_.idle_seconds)) + " s"};
  std::string id = new_id();
  while (live_.count(id)) id = new_id();
  live_.emplace(id, std::make_shared<LiveSession>(model, std::move(session)));
  ++opened_;
  return id;
}

std::shared_ptr<LiveSession> SessionTable::get(const std::string& id) {
  std::lock_guard lock(mu_);
  expire(std::chrono::steady_clock::now());
  const auto it = live_.find(id);
  if (it == live_.end())
    throw formats::ApiError{404, "unknown_session",
                            "no session " + printable(id, 40) + " (never opened, deleted, or idle for more than " +
                                std::to_string(int(cfg_.idle_seconds)) + " s)"};
  return it->second;
}

void SessionTable::close(const std::string& id) {
  get(id);  // 404 for an unknown one
  std::lock_guard lock(mu_);
  live_.erase(id);
}

int SessionTable::open_count() {
  std::lock_guard lock(mu_);
  expire(std::chrono::steady_clock::now());
  return int(live_.size());
}

std::string SessionTable::metrics_text() {
  const int open = open_count();
  std::lock_guard lock(mu_);
  char s[512];
  std::snprintf(
      s, sizeof s,
      "# HELP teach_sessions_open Live sessions (POST /v1/sessions) open now.\n# TYPE teach_sessions_open gauge\n"
      "teach_sessions_open %d\n"
      "# HELP teach_sessions_opened_total Sessions opened.\n# TYPE teach_sessions_opened_total counter\n"
      "teach_sessions_opened_total %llu\n"
      "# HELP teach_sessions_expired_total Sessions dropped after their idle time.\n"
      "# TYPE teach_sessions_expired_total counter\nteach_sessions_expired_total %llu\n",
      open, static_cast<unsigned long long>(opened_), static_cast<unsigned long long>(expired_));
  return s;
}

}  // namespace teach::serve
