#include "teach/core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace teach {

Progress::Progress(std::string label, int64_t total, Output output)
    : label_(std::move(label)),
      total_(total),
      tty_(::isatty(2) != 0),
      silent_(!tty_ && output == Output::tty_only),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  if (!finished_ && tty_) std::fputc('\n', stderr);
}

void Progress::update(int64_t done, const std::string& note) {
  done_ = done;
  draw(note, false);
}

void Progress::finish(const std::string& note) {
  done_ = total_;
  draw(note, true);
  if (tty_) std::fputc('\n', stderr);
  finished_ = true;
}

void Progress::draw(const std::string& note, bool force) {
  if (silent_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  if (!force && since < (tty_ ? 0.1 : 5.0)) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? double(done_) / elapsed : 0;
  const int64_t eta = rate > 0 ? int64_t(double(total_ - done_) / rate) : 0;
  constexpr int kWidth = 24;
  const int filled = total_ > 0 ? int(kWidth * done_ / total_) : kWidth;
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "%s%s [%s] %lld/%lld %.1f/s ETA %lld:%02lld %s%s", tty_ ? "\r" : "", label_.c_str(), bar.c_str(),
               static_cast<long long>(done_), static_cast<long long>(total_), rate, static_cast<long long>(eta / 60),
               static_cast<long long>(eta % 60), note.c_str(), tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
}

}  // namespace teach
