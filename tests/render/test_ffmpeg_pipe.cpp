// render/ffmpeg_pipe.h with stand-ins for ffmpeg (sh): frames reach the child's standard input
// in order, and every way it can fail is a one-line error: non-zero exit (with its log's first
// line), a reader that stops early, a feed that throws, a program that does not exist.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "errors.h"
#include "teach/render/ffmpeg_pipe.h"
#include "test_util.h"

using teach::render::run_ffmpeg;
using teach::render::Sink;

namespace {

auto frames(int n, size_t bytes) {
  return [n, bytes](const Sink& write) {
    std::vector<uint8_t> f(bytes);
    for (int i = 0; i < n; ++i) {
      std::fill(f.begin(), f.end(), uint8_t('a' + i));
      if (!write(f.data(), f.size())) return;
    }
  };
}

}  // namespace

TEST(FfmpegPipe, FramesReachTheChildInOrder) {
  teach::test::TempDir dir;
  const auto out = (dir / "got").string();
  run_ffmpeg("sh", {"-c", "cat > '" + out + "'"}, frames(3, 5), "to a test");
  EXPECT_EQ(teach::test::read_text(out), "aaaaabbbbbccccc");
}

TEST(FfmpegPipe, FailuresAreOneLine) {
  teach::test::expect_error_with(
      [] {
        run_ffmpeg("sh", {"-c", "cat > /dev/null; echo 'Invalid argument' >&2; exit 3"}, frames(2, 10), "x.mp4");
      },
      "render: ffmpeg failed x.mp4: Invalid argument");
  // Stops reading after 10 bytes while 8 MB are written: the broken pipe is an error, not SIGPIPE.
  teach::test::expect_error_with(
      [] {
        run_ffmpeg("sh", {"-c", "head -c 10 > /dev/null"}, frames(4, 2 << 20), "y");
      },
      "render: ffmpeg failed y");
  teach::test::expect_error_with(
      [] {
        run_ffmpeg(
            "sh", {"-c", "cat > /dev/null"}, [](const Sink&) { throw teach::Error("drawing failed"); }, "z");
      },
      "drawing failed");
  teach::test::expect_error_with([] { run_ffmpeg("teach-no-such-ffmpeg", {}, frames(1, 1), "w"); },
                                 "ffmpeg not found ('teach-no-such-ffmpeg')");
}
