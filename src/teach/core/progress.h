// A progress bar on stderr: "label [#####.....] 45/137 12.3/s ETA 0:07 note". Redrawn in place
// on a terminal; on a pipe or file, one line every few seconds and at the end (Output::always)
// or nothing at all (Output::tty_only). Not thread-safe: one thread updates it.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace teach {

class Progress {
 public:
  enum class Output { always, tty_only };
  Progress(std::string label, int64_t total, Output output = Output::always);
  ~Progress();
  // Advances to `done` (absolute) with an optional short note.
  void update(int64_t done, const std::string& note = "");
  void finish(const std::string& note = "");

 private:
  void draw(const std::string& note, bool force);
  std::string label_;
  int64_t total_, done_ = 0;
  bool tty_, silent_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace teach
