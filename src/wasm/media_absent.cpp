// The media backend of the WebAssembly build (teach/render/media_backend.h): no cairo and no
// ffmpeg in a browser, so videos and PNG frames are one-line errors (the site offers the formats
// the registry marks on_web).
#include "teach/core/error.h"
#include "teach/render/media_backend.h"

namespace teach::render {
namespace {

[[noreturn]] void absent() { throw Error("MP4, GIF and PNG output are not available in the WebAssembly build"); }

const MediaBackend kBackend = {
    [](const std::filesystem::path&, const body::MotionResult&, const RenderOptions&) { absent(); },
    [](const body::MotionResult&, int64_t, const RenderOptions&) -> std::vector<uint8_t> { absent(); },
    [](const std::filesystem::path&, const body::MotionResult&, int64_t, const RenderOptions&) { absent(); }};

}  // namespace
}  // namespace teach::render

extern "C" const teach::render::MediaBackend* teach_media_backend_v1() { return &teach::render::kBackend; }
