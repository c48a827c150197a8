// Pixel statistics of a PNG (decoded with cairo) for the viewer and video tests.
#pragma once

#include <cairo.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace teach::test {

struct PngStats {
  int width = 0, height = 0;
  int64_t differ = 0;     // pixels farther than 24 (max channel difference) from `bg`
  int64_t saturated = 0;  // max(r,g,b) - min(r,g,b) > 70: the figure's colours, not grey UI or grid
  int64_t bluish = 0;     // b > r + 60: left limbs
  int64_t orange = 0;     // r > b + 60: right limbs
};

// Counts over the rows [y0, y1) (y1 <= 0 means the height + y1).
inline PngStats png_stats(const std::filesystem::path& png, uint32_t bg_rgb, int y0 = 0, int y1 = 0) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(png.c_str());
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    const std::string why = cairo_status_to_string(cairo_surface_status(s));
    cairo_surface_destroy(s);
    throw std::runtime_error("cannot decode " + png.string() + ": " + why);
  }
  PngStats st;
  st.width = cairo_image_surface_get_width(s);
  st.height = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  if (y1 <= 0) y1 += st.height;
  const int br = int((bg_rgb >> 16) & 255), bgc = int((bg_rgb >> 8) & 255), bb = int(bg_rgb & 255);
  for (int y = std::max(0, y0); y < std::min(st.height, y1); ++y) {
    const auto* row = reinterpret_cast<const uint32_t*>(data + size_t(y) * size_t(stride));
    for (int x = 0; x < st.width; ++x) {
      const uint32_t p = row[x];
      const int r = int((p >> 16) & 255), g = int((p >> 8) & 255), b = int(p & 255);
      const int d = std::max({std::abs(r - br), std::abs(g - bgc), std::abs(b - bb)});
      if (d > 24) ++st.differ;
      if (std::max({r, g, b}) - std::min({r, g, b}) > 70) ++st.saturated;
      if (b > r + 60) ++st.bluish;
      if (r > b + 60) ++st.orange;
    }
  }
  cairo_surface_destroy(s);
  return st;
}

}  // namespace teach::test
