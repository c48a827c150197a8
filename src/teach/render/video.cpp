#include "teach/render/video.h"

#include "teach/core/plugin.h"
#include "teach/render/media_backend.h"

namespace teach::render {

const MediaBackend& media_backend() {
#if TEACH_PLUGINS
  static const MediaBackend* b = reinterpret_cast<const MediaBackend* (*)()>(
      plugin_symbol("teach_media", "teach_media_backend_v1", "MP4/GIF/PNG output, needs cairo"))();
#else
  static const MediaBackend* b = teach_media_backend_v1();
#endif
  return *b;
}

void render_video(const std::filesystem::path& out, const body::MotionResult& m, const RenderOptions& opts) {
  media_backend().render_video(out, m, opts);
}

std::vector<uint8_t> render_frame(const body::MotionResult& m, int64_t frame, const RenderOptions& opts) {
  return media_backend().render_frame(m, frame, opts);
}

void write_frame_png(const std::filesystem::path& out, const body::MotionResult& m, int64_t frame,
                     const RenderOptions& opts) {
  media_backend().write_frame_png(out, m, frame, opts);
}

}  // namespace teach::render
