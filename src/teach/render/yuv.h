// BGRA frames to the yuv420p ffmpeg's MP4 encoder reads, converted on the drawing threads (so
// that ffmpeg's one conversion thread is not the bottleneck and 2.7 times fewer bytes cross its
// pipe): BT.601, limited range, as ffmpeg's default conversion makes it. AVX2 where the CPU has
// it, the same integers in scalar code elsewhere.
#pragma once

#include <cstdint>

namespace teach::render {

enum class YuvPath { best, scalar };

// bgra: W x H opaque pixels (W, H even); out: W * H * 3 / 2 bytes (Y, then U, then V planes).
void bgra_to_yuv420p(const uint8_t* bgra, int W, int H, uint8_t* out, YuvPath path = YuvPath::best);

}  // namespace teach::render
