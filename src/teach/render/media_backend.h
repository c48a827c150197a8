// What the teach_media plugin exports (teach/core/plugin.h): the cairo renderer of
// render/video.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "teach/body/motion_result.h"
#include "teach/render/video.h"

namespace teach::render {

struct MediaBackend {
  void (*render_video)(const std::filesystem::path&, const body::MotionResult&, const RenderOptions&);
  std::vector<uint8_t> (*render_frame)(const body::MotionResult&, int64_t, const RenderOptions&);
  void (*write_frame_png)(const std::filesystem::path&, const body::MotionResult&, int64_t, const RenderOptions&);
};

// The plugin's table (loaded on first use), or the linked-in one without plugins.
const MediaBackend& media_backend();

}  // namespace teach::render

extern "C" const teach::render::MediaBackend* teach_media_backend_v1();
