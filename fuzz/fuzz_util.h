// Shared by the libFuzzer targets. A parser may refuse an input only with teach::Error (the
// one-line error the CLI prints); any other exception escapes the target, and libFuzzer
// reports it as a crash, like a sanitizer finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "teach/core/error.h"

namespace teach::fuzz {

// Runs `f`; a teach::Error is an accepted refusal, returns false.
template <typename F>
bool refused_cleanly(F&& f) {
  try {
    f();
    return true;
  } catch (const teach::Error& e) {
    const std::string_view msg = e.what();
    // The CLI's contract: the error is one line.
    if (msg.find_first_of("\n\r") != std::string_view::npos) {
      std::fprintf(stderr, "multi-line teach::Error: %s\n", e.what());
      std::abort();
    }
    return false;
  }
}

[[noreturn]] inline void invariant_failed(const char* what) {
  std::fprintf(stderr, "fuzz invariant failed: %s\n", what);
  std::abort();
}

// A per-process file on tmpfs for the readers that take a path (libzip opens by name).
inline std::filesystem::path scratch_file(const char* ext) {
  const char* dir = std::getenv("TEACH_FUZZ_TMP");
  std::filesystem::path base = dir ? dir : (std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp");
  return base / ("teach-fuzz-" + std::to_string(::getpid()) + ext);
}

inline void write_bytes(const std::filesystem::path& p, const uint8_t* data, size_t size) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  if (!f) invariant_failed("cannot write the scratch file");
}

}  // namespace teach::fuzz
