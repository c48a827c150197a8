// The ffmpeg child process the video writer feeds raw frames to, on its standard input.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace teach::render {

// write(bytes, size) for one frame; false once ffmpeg stopped reading.
using Sink = std::function<bool(const uint8_t*, size_t)>;

// Runs `ffmpeg` (a program name looked up on PATH, or a path) with `args`; `feed(write)` writes
// each frame in order. stdout is discarded, stderr goes to a temporary log whose first line names
// a failure. One-line teach::Error "render: ffmpeg failed <what>: ..." when it exits non-zero,
// stops reading early or `feed` throws; "ffmpeg not found" when the program does not exist.
void run_ffmpeg(const std::string& ffmpeg, const std::vector<std::string>& args,
                const std::function<void(const Sink&)>& feed, const std::string& what);

// Removes a file when it goes out of scope (ffmpeg's log, a GIF's palette).
struct TempFileGuard {
  std::filesystem::path p;
  ~TempFileGuard();
};

}  // namespace teach::render
