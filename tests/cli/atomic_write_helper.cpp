// Test helper for tests/cli/atomic_kill.sh: writes MIB mebibytes of 'x' to PATH through
// teach::write_file_atomic_via, one MiB every DELAY_MS milliseconds, printing "writing" once
// the temp file exists, so that the script can SIGKILL it in the middle of the write.
// Usage: atomic_write_helper PATH MIB DELAY_MS
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: atomic_write_helper PATH MIB DELAY_MS\n");
    return 2;
  }
  const int mib = std::atoi(argv[2]), delay = std::atoi(argv[3]);
  try {
    teach::write_file_atomic_via(argv[1], [&](const std::filesystem::path& tmp) {
      std::ofstream f(tmp, std::ios::binary);
      const std::string chunk(1 << 20, 'x');
      for (int i = 0; i < mib; ++i) {
        f.write(chunk.data(), std::streamsize(chunk.size()));
        f.flush();
        if (i == 0) std::printf("writing %s\n", tmp.c_str()), std::fflush(stdout);
        std::this_thread::sleep_for(std::chrono::milliseconds(delay));
      }
      if (!f) throw teach::Error("write failed");
    });
  } catch (const teach::Error& e) {
    std::fprintf(stderr, "teach: error: %s\n", e.what());
    return 1;
  }
  std::printf("done\n");
  return 0;
}
