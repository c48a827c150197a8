// Video rendering (cairo frames piped to Debian's ffmpeg): the MP4 and GIF are checked with
// ffprobe (frame count = motion frames, size, codec, pixel format) and a decoded frame is not
// blank; option, motion and ffmpeg failures are one-line errors that leave no file behind; the
// frames piped by the many-threaded renderer are the reference frames, in order; no progress
// bar off a terminal.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "io/png_pixels.h"
#include "motion_fixture.h"
#include "teach/core/error.h"
#include "teach/render/video.h"
#include "test_util.h"

namespace teach::render {
namespace {

namespace fs = std::filesystem;
using teach::test::run_command;
using teach::test::TempDir;

nlohmann::json ffprobe(const fs::path& f) {
  int st = 0;
  const std::string out = run_command(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=codec_name,width,height,pix_fmt,nb_read_frames,avg_frame_rate -of json '" +
          f.string() + "'",
      &st);
  if (st != 0) throw std::runtime_error("ffprobe failed on " + f.string());
  return nlohmann::json::parse(out)["streams"][0];
}

// Decodes video frame `n` of `f` to a PNG.
fs::path decode_frame(const fs::path& f, int n, const fs::path& png) {
  int st = 0;
  run_command("ffmpeg -v error -y -i '" + f.string() + "' -vf 'select=eq(n\\," + std::to_string(n) +
                  ")' -frames:v 1 '" + png.string() + "' 2>&1",
              &st);
  if (st != 0 || !fs::exists(png)) throw std::runtime_error("cannot decode frame " + std::to_string(n));
  return png;
}

std::vector<fs::path> files_in(const fs::path& d) {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(d)) v.push_back(e.path().filename());
  return v;
}

// The background gradient runs from #f1f4f7 (top) to #d8dee5 (bottom); #e5e9ee is within the
// tolerance of both halves' middle rows. Counted rows skip the caption and the timeline.
teach::test::PngStats scene_stats(const fs::path& png, int h) {
  return teach::test::png_stats(png, 0xe5e9ee, h / 6, h - h / 6);
}

TEST(RenderVideo, Mp4HasOneFramePerMotionFrameAndShowsTheFigure) {
  const auto m = fixtures::fixture_motion(90, 30);
  TempDir dir;
  const auto out = dir / "motion.mp4";
  RenderOptions o;
  o.width = 480;
  o.height = 360;
  render_video(out, m, o);
  const auto s = ffprobe(out);
  EXPECT_EQ(s["codec_name"], "h264");
  EXPECT_EQ(s["pix_fmt"], "yuv420p");
  EXPECT_EQ(s["width"], 480);
  EXPECT_EQ(s["height"], 360);
  EXPECT_EQ(s["avg_frame_rate"], "30/1");
  EXPECT_EQ(s["nb_read_frames"], "90");
  const auto st = scene_stats(decode_frame(out, 60, dir / "f60.png"), 360);
  EXPECT_EQ(st.width, 480);
  EXPECT_GT(st.differ, 1500) << "blank frame";
  EXPECT_GT(st.bluish, 150) << "no left limbs";
  EXPECT_GT(st.orange, 150) << "no right limbs";
  EXPECT_EQ(files_in(dir.path()).size(), 2u);  // the video and the decoded frame: no temp files
}

TEST(RenderVideo, GifHasOneFramePerMotionFrame) {
  const auto m = fixtures::fixture_motion(40, 20);
  TempDir dir;
  const auto out = dir / "motion.GIF";
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  render_video(out, m, o);
  const auto s = ffprobe(out);
  EXPECT_EQ(s["codec_name"], "gif");
  EXPECT_EQ(s["width"], 320);
  EXPECT_EQ(s["height"], 240);
  EXPECT_EQ(s["nb_read_frames"], "40");
  const auto st = scene_stats(decode_frame(out, 10, dir / "f10.png"), 240);
  EXPECT_GT(st.differ, 600) << "blank frame";
  EXPECT_GT(st.bluish, 50);
  EXPECT_GT(st.orange, 50);
  EXPECT_EQ(files_in(dir.path()).size(), 2u);
}

TEST(RenderVideo, FramesFollowTheMotion) {
  // The figure moves between frames, the caption changes with the action, and the same frame
  // renders to the same bytes.
  const auto m = fixtures::fixture_motion(90, 30);
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  const auto a = render_frame(m, 10, o), b = render_frame(m, 20, o), c = render_frame(m, 80, o);
  ASSERT_EQ(a.size(), size_t(320 * 240 * 4));
  EXPECT_EQ(render_frame(m, 10, o), a);
  auto diff = [](const std::vector<uint8_t>& x, const std::vector<uint8_t>& y) {
    int64_t n = 0;
    for (size_t i = 0; i < x.size(); i += 4) n += x[i] != y[i] || x[i + 1] != y[i + 1] || x[i + 2] != y[i + 2];
    return n;
  };
  EXPECT_GT(diff(a, b), 300);
  EXPECT_GT(diff(b, c), 300);
  for (size_t i = 3; i < a.size(); i += 4) ASSERT_EQ(a[i], 255) << "not opaque";
  EXPECT_THROW((void)render_frame(m, 90, o), Error);
  EXPECT_THROW((void)render_frame(m, -1, o), Error);
  TempDir dir;
  write_frame_png(dir / "f.png", m, 30, o);
  const auto st = teach::test::png_stats(dir / "f.png", 0xe5e9ee);
  EXPECT_EQ(st.width, 320);
  EXPECT_GT(st.differ, 500);
}

void expect_one_line_error(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no error (wanted '" << needle << "')";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(RenderVideo, ErrorsAreOneLineAndLeaveNoFile) {
  const auto m = fixtures::fixture_motion(30, 30);
  TempDir dir;
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  const auto out = dir / "v.mp4";
  expect_one_line_error([&] { render_video(dir / "v.avi", m, o); }, "must end in .mp4 or .gif");
  expect_one_line_error([&] { render_video(dir / "v", m, o); }, "must end in .mp4 or .gif");
  RenderOptions odd = o;
  odd.width = 161;
  expect_one_line_error([&] { render_video(out, m, odd); }, "161x120");
  RenderOptions tiny = o;
  tiny.height = 2;
  expect_one_line_error([&] { render_video(out, m, tiny); }, "is not allowed");
  auto bad = m;
  bad.frames = 0;
  expect_one_line_error([&] { render_video(out, bad, o); }, "motion: no frames");
  RenderOptions no_ffmpeg = o;
  no_ffmpeg.ffmpeg = "teach-no-such-ffmpeg";
  expect_one_line_error([&] { render_video(out, m, no_ffmpeg); }, "ffmpeg not found");
  expect_one_line_error([&] { render_video(dir / "v.gif", m, no_ffmpeg); }, "ffmpeg not found");
  // ffmpeg that fails at once (it rejects an unknown option): its message, and no file.
  const auto fake = dir / "fake-ffmpeg";
  teach::test::write_text(fake, "#!/bin/sh\necho 'fake-ffmpeg: refusing to encode' >&2\nexit 3\n");
  fs::permissions(fake, fs::perms::owner_all);
  RenderOptions failing = o;
  failing.ffmpeg = fake.string();
  expect_one_line_error([&] { render_video(out, m, failing); }, "fake-ffmpeg: refusing to encode");
  EXPECT_EQ(files_in(dir.path()), std::vector<fs::path>{"fake-ffmpeg"});
  // A missing directory: ffmpeg cannot create the temp file.
  expect_one_line_error([&] { render_video(dir / "no-dir" / "v.mp4", m, o); }, "ffmpeg failed");
}

TEST(RenderVideo, AFailedRenderKeepsThePreviousVideo) {
  const auto m = fixtures::fixture_motion(30, 30);
  TempDir dir;
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  const auto out = dir / "v.mp4";
  render_video(out, m, o);
  const std::string before = teach::test::read_text(out);
  auto bad = m;
  bad.transl.pop_back();
  EXPECT_THROW(render_video(out, bad, o), Error);
  RenderOptions failing = o;
  failing.ffmpeg = "false";
  EXPECT_THROW(render_video(out, m, failing), Error);
  EXPECT_EQ(teach::test::read_text(out), before);
  EXPECT_EQ(files_in(dir.path()).size(), 1u);
}

// An ffmpeg stand-in that appends the frames it is given to `capture` and writes its output
// file (the last argument), so that render_video succeeds; the frames are what teach piped.
fs::path capturing_ffmpeg(const fs::path& dir, const fs::path& capture) {
  const auto fake = dir / "capture-ffmpeg";
  teach::test::write_text(
      fake, "#!/bin/sh\ncat >> '" + capture.string() + "'\nfor last; do :; done\necho video > \"$last\"\n");
  fs::permissions(fake, fs::perms::owner_all);
  return fake;
}

std::vector<uint8_t> read_bytes(const fs::path& p) {
  const std::string s = teach::test::read_text(p);
  return {s.begin(), s.end()};
}

TEST(RenderVideo, FramesDrawnOnManyThreadsAreTheReferenceFramesInOrder) {
  // The GIF pipes BGRA: 24 palette samples, then every frame. With 1, 2 and 5 threads each
  // frame must be render_frame's (drawn alone from scratch), byte for byte, in order.
  const auto m = fixtures::fixture_motion(45, 30);
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  const size_t bytes = size_t(o.width) * size_t(o.height) * 4;
  std::vector<std::vector<uint8_t>> ref;
  for (int64_t t = 0; t < m.frames; ++t) ref.push_back(render_frame(m, t, o));
  std::vector<uint8_t> want;
  for (int64_t i = 0; i < 24; ++i) {
    const auto& f = ref[size_t(i * (m.frames - 1) / 23)];
    want.insert(want.end(), f.begin(), f.end());
  }
  for (const auto& f : ref) want.insert(want.end(), f.begin(), f.end());
  for (int threads : {1, 2, 5}) {
    TempDir dir;
    const auto capture = dir / "frames.bgra";
    RenderOptions p = o;
    p.ffmpeg = capturing_ffmpeg(dir.path(), capture).string();
    p.threads = threads;
    render_video(dir / "v.gif", m, p);
    const auto got = read_bytes(capture);
    ASSERT_EQ(got.size(), want.size()) << threads << " threads";
    for (size_t f = 0; f < want.size() / bytes; ++f)
      ASSERT_TRUE(std::equal(got.begin() + ptrdiff_t(f * bytes), got.begin() + ptrdiff_t((f + 1) * bytes),
                             want.begin() + ptrdiff_t(f * bytes)))
          << "piped frame " << f << " differs from the reference, " << threads << " threads";
  }
}

TEST(RenderVideo, Mp4PipesYuv420pFramesCloseToTheReference) {
  // The MP4 pipes yuv420p converted on the drawing threads: as many bytes as the frames need,
  // and each frame's luma and chroma (the mean of 2 x 2 pixels) that of the reference frame
  // (BT.601, limited range) within one level. 168 x 122 leaves a tail for the scalar code
  // beside the vectorized one (32 luma, 16 chroma samples a step).
  const auto m = fixtures::fixture_motion(20, 30);
  for (const auto& [w, h] : {std::pair{160, 120}, std::pair{168, 122}}) {
    RenderOptions o;
    o.width = w;
    o.height = h;
    o.threads = 3;
    TempDir dir;
    const auto capture = dir / "frames.yuv";
    RenderOptions p = o;
    p.ffmpeg = capturing_ffmpeg(dir.path(), capture).string();
    render_video(dir / "v.mp4", m, p);
    const auto got = read_bytes(capture);
    const size_t W = size_t(w), H = size_t(h), n = W * H, frame = n * 3 / 2;
    ASSERT_EQ(got.size(), frame * size_t(m.frames));
    for (int64_t t = 0; t < m.frames; t += 7) {
      const auto ref = render_frame(m, t, o);
      const uint8_t* f = got.data() + size_t(t) * frame;
      int worst = 0;
      for (size_t i = 0; i < n; ++i) {
        const double y = 16 + 219.0 / 255 * (0.299 * ref[4 * i + 2] + 0.587 * ref[4 * i + 1] + 0.114 * ref[4 * i]);
        worst = std::max(worst, int(std::abs(std::lround(y) - f[i])));
      }
      for (size_t cy = 0; cy < H / 2; ++cy)
        for (size_t cx = 0; cx < W / 2; ++cx) {
          double c[3] = {0, 0, 0};  // mean B, G, R of the 2 x 2 pixels
          for (size_t k = 0; k < 4; ++k) {
            const size_t i = (2 * cy + k / 2) * W + 2 * cx + k % 2;
            for (size_t ch = 0; ch < 3; ++ch) c[ch] += ref[4 * i + ch] / 4.0;
          }
          const double luma = 0.299 * c[2] + 0.587 * c[1] + 0.114 * c[0];
          const double u = 128 + 224.0 / 255 * (c[0] - luma) / (2 * (1 - 0.114));
          const double v = 128 + 224.0 / 255 * (c[2] - luma) / (2 * (1 - 0.299));
          const size_t j = cy * (W / 2) + cx;
          worst = std::max(worst, int(std::abs(std::lround(u) - f[n + j])));
          worst = std::max(worst, int(std::abs(std::lround(v) - f[n + n / 4 + j])));
        }
      EXPECT_LE(worst, 1) << w << "x" << h << " frame " << t;
    }
  }
}

TEST(RenderVideo, NoProgressBarWhenStderrIsNotATerminal) {
  // progress = true draws a bar only on a terminal; the test's stderr goes to a file here.
  const auto m = fixtures::fixture_motion(30, 30);
  TempDir dir;
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  o.progress = true;
  const auto err = dir / "stderr.txt";
  fflush(stderr);
  const int saved = ::dup(2);
  const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ASSERT_GE(fd, 0);
  ::dup2(fd, 2);
  ::close(fd);
  render_video(dir / "v.mp4", m, o);
  render_video(dir / "v.gif", m, o);
  fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  EXPECT_EQ(teach::test::read_text(err), "");
}

}  // namespace
}  // namespace teach::render
