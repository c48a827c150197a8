// MP4 / GIF rendering of a motion: each frame is drawn with cairo (a stick figure seen from a
// three-quarter front view that follows the root, a ground grid with the root's path and a soft
// shadow, the current prompt as a caption, a timeline of the prompts with a progress bar), on
// every core in frame order, and piped raw to Debian's ffmpeg, which writes a temp file next to
// the output that is then renamed over it (no partial files). MP4: yuv420p frames (converted on
// the drawing threads) to H.264 (libx264, settings in src/plugins/media/video_cairo.cpp). GIF:
// BGRA frames; a palette made from sample frames in a first pass, then applied to every frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "teach/body/motion_result.h"

namespace teach::render {

struct RenderOptions {
  int width = 640;                // pixels, even, 64..7680
  int height = 480;               // pixels, even, 64..4320
  std::string ffmpeg = "ffmpeg";  // program name (looked up on PATH) or path
  int threads = 0;                // threads drawing frames; 0: TEACH_THREADS, else every hardware thread
  bool progress = false;          // a progress bar on stderr when it is a terminal (nothing otherwise)
};

// Writes `out` (.mp4 or .gif, by its extension) with one video frame per motion frame at the
// motion's fps. Frames are drawn on `opts.threads` threads while ffmpeg encodes the earlier
// ones; each is the same image as render_frame's. Throws teach::Error (one line) on a bad option
// or motion, when ffmpeg is missing, or when it fails; `out` is then left as it was.
void render_video(const std::filesystem::path& out, const body::MotionResult& m, const RenderOptions& opts = {});

// One frame as the video shows it, as an opaque image: BGRA bytes (cairo's ARGB32 on a
// little-endian machine), `opts.height` rows of `opts.width * 4` bytes.
std::vector<uint8_t> render_frame(const body::MotionResult& m, int64_t frame, const RenderOptions& opts = {});

// Frame `frame` as a PNG file (for previews), written atomically.
void write_frame_png(const std::filesystem::path& out, const body::MotionResult& m, int64_t frame,
                     const RenderOptions& opts = {});

}  // namespace teach::render
