// The teach_media plugin: the renderer's render_video, render_frame and write_frame_png of
// teach/render/video.h on cairo and ffmpeg (the core forwards to these).
#include "teach/render/ffmpeg_pipe.h"
#include "teach/render/media_backend.h"
#include "teach/render/yuv.h"

#include <cairo.h>
#if defined(__x86_64__) && defined(__GNUC__)
#endif

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "teach/body/skeleton.h"
#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/mat3.h"
#include "teach/core/progress.h"
#include "teach/runtime/runtime.h"

extern char** environ;

namespace teach::render {

namespace {

using V3 = Vec3;  // core/mat3.h

V3 normalized(const V3& a) {
  const double n = norm(a);
  return n > 1e-12 ? (1 / n) * a : V3{0, 0, 0};
}

// Joint j of frame t as a vector.
V3 joint_at(const body::MotionResult& m, int64_t t, int j) {
  const auto p = m.joint(t, j);
  return {p[0], p[1], p[2]};
}

struct Rgb {
  double r, g, b;
};
Rgb hex(unsigned c) { return {((c >> 16) & 255) / 255.0, ((c >> 8) & 255) / 255.0, (c & 255) / 255.0}; }
void set(cairo_t* cr, const Rgb& c, double a = 1) { cairo_set_source_rgba(cr, c.r, c.g, c.b, a); }

const Rgb kBgTop = hex(0xf1f4f7), kBgBottom = hex(0xd8dee5);
const Rgb kGrid = hex(0x8a96a3), kInk = hex(0x1f2933), kMuted = hex(0x52606d);
const Rgb kAccent = hex(0xe8663d);
// Centre (spine, head), left limbs, right limbs.
const std::array<Rgb, 3> kSide = {hex(0x3e4c59), hex(0x2f7fd1), hex(0xe8663d)};
const std::array<Rgb, 3> kSideDark = {hex(0x1f2933), hex(0x1b4f86), hex(0x9c3b1d)};

int side_of(int j) {
  const auto n = body::kJointNames[size_t(j)];
  return n.starts_with("left") ? 1 : n.starts_with("right") ? 2 : 0;
}

// A pinhole camera in teach's Z-up world that looks at a target.
struct Camera {
  V3 eye, right, up, fwd;
  double focal = 1, cx = 0, cy = 0;
  // Camera-space point: x right, y up, z depth (> 0 in front).
  V3 to_cam(const V3& p) const {
    const V3 d = p - eye;
    return {dot(d, right), dot(d, up), dot(d, fwd)};
  }
  std::array<double, 2> screen(const V3& c) const { return {cx + focal * c[0] / c[2], cy - focal * c[1] / c[2]}; }
};

constexpr double kNear = 0.15;

// Everything about the motion that does not change from frame to frame.
struct Scene {
  const body::MotionResult& m;
  int W, H;
  double s;                // UI scale: 1 at 480 rows
  std::vector<V3> follow;  // smoothed camera target per frame
  double target_z = 0.8;
  double azimuth = 0;  // horizontal direction from the target to the camera
  std::vector<int64_t> starts;

  Scene(const body::MotionResult& motion, int w, int h) : m(motion), W(w), H(h), s(h / 480.0) {
    const int64_t T = m.frames;
    double mean_z = 0;
    for (int64_t t = 0; t < T; ++t) mean_z += m.joint(t, 0)[2] / double(T);
    target_z = std::max(0.5, 0.85 * mean_z);
    const int64_t win = std::max<int64_t>(1, int64_t(std::lround(m.fps / 2)));
    follow.resize(static_cast<size_t>(T));
    for (int64_t t = 0; t < T; ++t) {
      double x = 0, y = 0;
      int64_t n = 0;
      for (int64_t u = std::max<int64_t>(0, t - win); u <= std::min(T - 1, t + win); ++u, ++n) {
        x += m.joint(u, 0)[0];
        y += m.joint(u, 0)[1];
      }
      follow[size_t(t)] = {x / double(n), y / double(n), target_z};
    }
    // Three-quarter front view of the body at frame 0: forward = (left hip - right hip) x up.
    const V3 across = joint_at(m, 0, body::kLeftHip) - joint_at(m, 0, body::kRightHip);
    const V3 fwd = normalized(cross({across[0], across[1], 0}, {0, 0, 1}));
    azimuth = (fwd[0] == 0 && fwd[1] == 0 ? -M_PI / 2 : std::atan2(fwd[1], fwd[0])) + 0.6;
    int64_t acc = 0;
    for (auto l : m.lengths) starts.push_back(acc), acc += l;
    if (starts.empty()) starts.push_back(0);
  }

  Camera camera(int64_t t) const {
    const double el = 0.24, dist = 4.4, fov = 40 * M_PI / 180;
    const V3& target = follow[size_t(t)];
    const V3 dir{std::cos(el) * std::cos(azimuth), std::cos(el) * std::sin(azimuth), std::sin(el)};
    Camera c;
    c.eye = target + dist * dir;
    c.fwd = -1.0 * dir;
    c.right = normalized(cross(c.fwd, {0, 0, 1}));
    c.up = cross(c.right, c.fwd);
    c.focal = (H / 2.0) / std::tan(fov / 2);
    c.cx = W / 2.0;
    c.cy = H * 0.52;
    return c;
  }
};

// A 3D segment clipped to the near plane; false when wholly behind it.
bool clip_segment(const Camera& cam, V3 a, V3 b, std::array<double, 2>& pa, std::array<double, 2>& pb) {
  V3 ca = cam.to_cam(a), cb = cam.to_cam(b);
  if (ca[2] < kNear && cb[2] < kNear) return false;
  if (ca[2] < kNear || cb[2] < kNear) {
    const double u = (kNear - ca[2]) / (cb[2] - ca[2]);
    const V3 c = ca + u * (cb - ca);
    (ca[2] < kNear ? ca : cb) = c;
  }
  pa = cam.screen(ca);
  pb = cam.screen(cb);
  return true;
}

void rounded_rect(cairo_t* cr, double x, double y, double w, double h, double r) {
  r = std::min({r, w / 2, h / 2});
  cairo_new_sub_path(cr);
  cairo_arc(cr, x + w - r, y + r, r, -M_PI / 2, 0);
  cairo_arc(cr, x + w - r, y + h - r, r, 0, M_PI / 2);
  cairo_arc(cr, x + r, y + h - r, r, M_PI / 2, M_PI);
  cairo_arc(cr, x + r, y + r, r, M_PI, 3 * M_PI / 2);
  cairo_close_path(cr);
}

// `text` cut (at a UTF-8 boundary) and ended with "..." so that it fits `max_w`.
std::string fit_text(cairo_t* cr, const std::string& text, double max_w) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  if (e.x_advance <= max_w) return text;
  std::string t = text;
  while (!t.empty()) {
    do t.pop_back();
    while (!t.empty() && (static_cast<unsigned char>(t.back()) & 0xC0) == 0x80);
    if (!t.empty()) t.pop_back();  // the lead byte of the cut character (or an ASCII one)
    std::string c = t + "...";
    cairo_text_extents(cr, c.c_str(), &e);
    if (e.x_advance <= max_w) return c;
  }
  return "";
}

void draw_background(cairo_t* cr, const Scene& sc) {
  cairo_pattern_t* g = cairo_pattern_create_linear(0, 0, 0, sc.H);
  cairo_pattern_add_color_stop_rgb(g, 0, kBgTop.r, kBgTop.g, kBgTop.b);
  cairo_pattern_add_color_stop_rgb(g, 1, kBgBottom.r, kBgBottom.g, kBgBottom.b);
  cairo_set_source(cr, g);
  cairo_paint(cr);
  cairo_pattern_destroy(g);
}

// True when a stroke of `width` from a to b (any cap) leaves every pixel of the frame as it
// is: both ends lie beyond the same edge by more than the stroke's reach and antialiasing.
bool off_frame(const Scene& sc, const std::array<double, 2>& a, const std::array<double, 2>& b, double width) {
  const double r = width + 2;
  return std::max(a[0], b[0]) < -r || std::min(a[0], b[0]) > sc.W + r || std::max(a[1], b[1]) < -r ||
         std::min(a[1], b[1]) > sc.H + r;
}

// The share of a pixel (a unit square) on the far side of a line at signed distance x from its
// centre, the line's normal along a unit (nx, ny): the pixel's area projected onto the normal is
// a trapezoid (a box of width |nx| convolved with one of width |ny|), and this is its CDF.
struct PixelFootprint {
  double a, b;  // the larger and the smaller of |nx|, |ny|
  PixelFootprint(double nx, double ny)
      : a(std::max(std::abs(nx), std::abs(ny))), b(std::min(std::abs(nx), std::abs(ny))) {}
  double cdf(double x) const {
    const double half = (a + b) / 2;
    if (x <= -half) return 0;
    if (x >= half) return 1;
    if (b < 1e-9) return x / a + 0.5;
    if (x < 0) return 1 - upper(-x);
    return upper(x);
  }
  double upper(double x) const {  // x in [0, half)
    const double flat = (a - b) / 2;
    if (x <= flat) return 0.5 + x / a;
    const double r = (a + b) / 2 - x;
    return 1 - r * r / (2 * a * b);
  }
};

// An opaque pixel (cairo's ARGB32 word) with `ink` (B, G, R in 0..255) at alpha A OVER it:
// each channel ink A + d (1 - A), rounded.
inline uint32_t blend_over(uint32_t p, const std::array<double, 3>& ink, double A) {
  const double k = 1 - A;
  const uint32_t b = uint32_t(ink[0] * A + double(p & 255) * k + 0.5);
  const uint32_t g = uint32_t(ink[1] * A + double((p >> 8) & 255) * k + 0.5);
  const uint32_t r = uint32_t(ink[2] * A + double((p >> 16) & 255) * k + 0.5);
  return 0xff000000u | b | (g << 8) | (r << 16);
}

// One grid line on the frame's pixels: a band of `width` from pa to pb (butt ends) made of
// pieces, piece i from s[i] to s[i + 1] (distances from pa along it) with alpha[i]. Each pixel
// takes kGrid with the alpha of the band's exact area over it (pixel coverage across times the
// coverage-weighted alpha of the pieces along), composited OVER, as cairo would stroke each piece.
void stroke_grid_line(uint32_t* px, int stride_px, const Scene& sc, const std::array<double, 2>& pa,
                      const std::array<double, 2>& pb, double width, const std::vector<double>& s,
                      const std::vector<double>& alpha) {
  const double dx = pb[0] - pa[0], dy = pb[1] - pa[1], len = std::hypot(dx, dy);
  if (len < 1e-9) return;
  const double ux = dx / len, uy = dy / len;  // along; the normal is (-uy, ux)
  const PixelFootprint fp(ux, uy);
  const double h = width / 2, reach = (fp.a + fp.b) / 2, band = h + reach;
  const std::array<double, 3> ink = {kGrid.b * 255, kGrid.g * 255, kGrid.r * 255};
  size_t i = 0;  // the first piece under the pixel's footprint (pixels come in order along the line)
  // Pixel (x, y) whose centre is `e` across from the line and `along` it from pa.
  auto shade = [&](int x, int y, double e, double along) {
    const double across = fp.cdf(h - e) - fp.cdf(-h - e);
    if (across <= 0) return;
    while (i + 2 < s.size() && s[i + 1] <= along - reach) ++i;
    while (i > 0 && s[i] > along - reach) --i;
    double w = 0;
    if (s[i] <= along - reach && (i + 1 >= s.size() || s[i + 1] >= along + reach)) {
      w = i + 1 < s.size() ? alpha[i] : 0;
    } else {
      for (size_t j = i; j + 1 < s.size() && s[j] < along + reach; ++j)
        w += alpha[j] * (fp.cdf(s[j + 1] - along) - fp.cdf(s[j] - along));
    }
    const double A = across * w;
    if (A <= 0) return;
    uint32_t& p = px[size_t(y) * size_t(stride_px) + size_t(x)];
    p = blend_over(p, ink, A);
  };
  // Rows (or columns) of each column (row) whose centres are within `band` across the line:
  // moving by one pixel along the minor axis moves `e` by ux (uy).
  if (std::abs(ux) >= std::abs(uy)) {  // more horizontal: by columns
    const int x0 = std::max(0, int(std::floor(std::min(pa[0], pb[0]) - 1)));
    const int x1 = std::min(sc.W - 1, int(std::ceil(std::max(pa[0], pb[0]) + 1)));
    const double slope = dy / dx, lim = band / std::abs(ux);
    for (int x = x0; x <= x1; ++x) {
      const double cx = x + 0.5 - pa[0], yc = pa[1] + cx * slope;  // the line's centre at this column
      const int y0 = std::max(0, int(std::ceil(yc - lim - 0.5))),
                y1 = std::min(sc.H - 1, int(std::floor(yc + lim - 0.5)));
      for (int y = y0; y <= y1; ++y) {
        const double cy = y + 0.5 - pa[1];
        shade(x, y, -uy * cx + ux * cy, ux * cx + uy * cy);
      }
    }
  } else {  // more vertical: by rows
    const int y0 = std::max(0, int(std::floor(std::min(pa[1], pb[1]) - 1)));
    const int y1 = std::min(sc.H - 1, int(std::ceil(std::max(pa[1], pb[1]) + 1)));
    const double slope = dx / dy, lim = band / std::abs(uy);
    for (int y = y0; y <= y1; ++y) {
      const double cy = y + 0.5 - pa[1], xc = pa[0] + cy * slope;
      const int x0 = std::max(0, int(std::ceil(xc - lim - 0.5))),
                x1 = std::min(sc.W - 1, int(std::floor(xc + lim - 0.5)));
      for (int x = x0; x <= x1; ++x) {
        const double cx = x + 0.5 - pa[0];
        shade(x, y, -uy * cx + ux * cy, ux * cx + uy * cy);
      }
    }
  }
}

// Below this alpha a piece changes no 8-bit pixel (kGrid over the background moves a channel by
// at most 103 levels: 103 * alpha < 0.5; the same as cairo's cut, 8-bit alpha 0).
constexpr double kFaintest = 0.5 / 128;

// The root's path on the ground: a polyline of `width` with round caps and joins, i.e. the union
// of the capsules (the points within width / 2) of its steps, composited OVER once, as one cairo
// stroke of the polyline is. Coverage is sampled on 8 rows a pixel, 16 samples across each
// (cairo: 15 rows, exact across): every step marks the samples inside its capsule (a union: a
// sample is in or not, however many steps overlap), and a pixel's coverage is the share of its
// samples marked; within 9/255 of cairo's pixels (bench/RESULTS.md). Cairo's stroker and scan
// converter took about a quarter of a frame's drawing for the two strokes of up to 1,920 steps.
// The frame is done in strips of kStrip rows, so that the scratch stays small at any size.
class PathCoverage {
 public:
  struct Step {
    std::array<double, 2> a, b;
    bool joined;  // the previous step ended at a (its cap there covers this one's)
  };
  PathCoverage(const Scene& sc, double width) : W_(sc.W), H_(sc.H), h_(width / 2) {}

  // The steps in `ink` at `alpha` times each pixel's coverage OVER the pixels.
  void draw(const std::vector<Step>& steps, uint32_t* px, int stride_px, const Rgb& ink, double alpha) {
    if (steps.empty()) return;
    static thread_local std::vector<uint16_t> scratch;  // left cleared after use
    static thread_local std::vector<int> spans;
    scratch.resize(size_t(W_) * kStrip * kSubRows);
    spans.resize(2 * kStrip);
    bits_ = scratch.data(), lo_ = spans.data(), hi_ = lo_ + kStrip;
    double top = HUGE_VAL, bottom = -HUGE_VAL;
    for (const auto& st : steps) top = std::min({top, st.a[1], st.b[1]}), bottom = std::max({bottom, st.a[1], st.b[1]});
    // (Clamped before converting: a step clipped at the near plane can end far off the frame.)
    const int first = int(std::max(0.0, std::floor(top - h_)));
    const int last = int(std::min(H_ - 1.0, std::floor(bottom + h_)));
    for (int s0 = first; s0 <= last; s0 += kStrip) {
      y0_ = s0, y1_ = std::min(last, s0 + kStrip - 1);
      std::fill(lo_, lo_ + kStrip, W_), std::fill(hi_, hi_ + kStrip, -1);
      for (const auto& st : steps) {
        if (std::max(st.a[1], st.b[1]) + h_ < y0_ || std::min(st.a[1], st.b[1]) - h_ >= y1_ + 1) continue;
        add(st.a, st.b, st.joined);
      }
      composite(px, stride_px, ink, alpha);
    }
  }

 private:
  static constexpr int kSubRows = 8, kStrip = 64;
  static constexpr std::array<uint8_t, 256> kBits = [] {  // set bits of each byte
    std::array<uint8_t, 256> t{};
    for (int i = 0; i < 256; ++i) t[size_t(i)] = uint8_t(std::popcount(unsigned(i)));
    return t;
  }();

  // Marks the samples of rows y0_..y1_ inside the capsule from a to b.
  void add(const std::array<double, 2>& a, const std::array<double, 2>& b, bool joined) {
    const double h = h_, h2 = h * h;
    const double dx = b[0] - a[0], dy = b[1] - a[1], len = std::sqrt(dx * dx + dy * dy);
    const double top = std::min(a[1], b[1]) - h, bottom = std::max(a[1], b[1]) + h;
    const int r0 = int(std::max(double(y0_), std::floor(top))), r1 = int(std::min(double(y1_), std::floor(bottom)));
    // The band |n . (p - a)| <= h, 0 <= u . (p - a) <= len on the sample row at height Y = ys - a[1]
    // is x - a[0] in [max(s1 Y + l1, s2 Y + l2), min(s1 Y + u1, s2 Y + u2)] (each constraint an
    // interval of x, or a range of Y where it does not depend on x).
    const bool band = len > 1e-12;
    const double ux = band ? dx / len : 1, uy = band ? dy / len : 0;
    double s1 = 0, l1 = -HUGE_VAL, u1 = HUGE_VAL, s2 = 0, l2 = -HUGE_VAL, u2 = HUGE_VAL;
    double ylo = -HUGE_VAL, yhi = HUGE_VAL;
    if (std::abs(uy) > 1e-12) {  // -h <= -uy X + ux Y <= h
      s1 = ux / uy, l1 = -std::abs(h / uy), u1 = std::abs(h / uy);
    } else {  // horizontal: |Y| <= h
      ylo = std::max(ylo, -h), yhi = std::min(yhi, h);
    }
    if (std::abs(ux) > 1e-12) {  // 0 <= ux X + uy Y <= len
      s2 = -uy / ux, l2 = std::min(0.0, len / ux), u2 = std::max(0.0, len / ux);
    } else {  // vertical: 0 <= uy Y <= len
      ylo = std::max(ylo, std::min(0.0, len * uy)), yhi = std::min(yhi, std::max(0.0, len * uy));
    }
    for (int y = r0; y <= r1; ++y) {
      uint16_t* rows = bits_ + size_t(y - y0_) * size_t(W_) * kSubRows;
      int plo = W_, phi = -1;
      // The sample rows (at y + (k + 0.5) / kSubRows) within [top, bottom].
      const int k0 = int(std::max(0.0, std::ceil((top - y) * kSubRows - 0.5)));
      const int k1 = int(std::min(kSubRows - 1.0, std::floor((bottom - y) * kSubRows - 0.5)));
      for (int k = k0; k <= k1; ++k) {
        const double ys = y + (k + 0.5) / kSubRows;
        double lo = HUGE_VAL, hi = -HUGE_VAL;
        const double ea = ys - a[1], eb = ys - b[1];
        if (!joined && ea * ea < h2) {  // the round caps (and joins)
          const double w = std::sqrt(h2 - ea * ea);
          lo = a[0] - w, hi = a[0] + w;
        }
        if (eb * eb < h2) {
          const double w = std::sqrt(h2 - eb * eb);
          lo = std::min(lo, b[0] - w), hi = std::max(hi, b[0] + w);
        }
        if (band && ea >= ylo && ea <= yhi) {
          const double x0 = std::max(s1 * ea + l1, s2 * ea + l2), x1 = std::min(s1 * ea + u1, s2 * ea + u2);
          if (x0 <= x1) lo = std::min(lo, a[0] + x0), hi = std::max(hi, a[0] + x1);
        }
        // Samples j at (j + 0.5) / 16 across, j0 = ceil(16 lo - 0.5) to j1 = floor(16 hi - 0.5)
        // within the frame (both >= 0 here, so that truncation rounds them).
        const double v0 = std::max(0.0, lo * 16 - 0.5), v1 = std::min(16.0 * W_ - 1, hi * 16 - 0.5);
        if (!(v0 <= v1)) continue;
        const int t0 = int(v0), j0 = t0 + (double(t0) < v0), j1 = int(v1);
        if (j0 > j1) continue;
        uint16_t* row = rows + k;  // pixel p's mask at row[p * kSubRows]
        const int p0 = j0 >> 4, p1 = j1 >> 4;
        uint16_t& m0 = row[size_t(p0) * kSubRows];
        if (p0 == p1) {
          m0 = uint16_t(m0 | (((2u << (j1 & 15)) - 1) & ~((1u << (j0 & 15)) - 1)));
        } else {
          m0 = uint16_t(m0 | ~((1u << (j0 & 15)) - 1));
          for (int p = p0 + 1; p < p1; ++p) row[size_t(p) * kSubRows] = 0xffff;
          uint16_t& m1 = row[size_t(p1) * kSubRows];
          m1 = uint16_t(m1 | ((2u << (j1 & 15)) - 1));
        }
        plo = std::min(plo, p0), phi = std::max(phi, p1);
      }
      if (phi < 0) continue;
      lo_[y - y0_] = std::min(lo_[y - y0_], plo), hi_[y - y0_] = std::max(hi_[y - y0_], phi);
    }
  }

  // The strip's marked pixels OVER the frame; clears the scratch.
  void composite(uint32_t* px, int stride_px, const Rgb& ink, double alpha) {
    const std::array<double, 3> c = {ink.b * 255, ink.g * 255, ink.r * 255};
    for (int y = y0_; y <= y1_; ++y) {
      uint16_t* rows = bits_ + size_t(y - y0_) * size_t(W_) * kSubRows;
      uint32_t* prow = px + size_t(y) * size_t(stride_px);
      for (int x = lo_[y - y0_]; x <= hi_[y - y0_]; ++x) {
        uint16_t* m = rows + size_t(x) * kSubRows;
        unsigned any = 0;
        for (int k = 0; k < kSubRows; ++k) any |= m[k];
        if (any == 0) continue;
        int n = 0;
        for (int k = 0; k < kSubRows; ++k) n += kBits[m[k] & 255] + kBits[m[k] >> 8], m[k] = 0;
        prow[x] = blend_over(prow[x], c, alpha * n / (16.0 * kSubRows));
      }
    }
  }

  uint16_t* bits_ = nullptr;           // per pixel of the strip (rows of W), kSubRows masks of 16 samples
  int *lo_ = nullptr, *hi_ = nullptr;  // the columns marked in each row of the strip (none: lo_ > hi_)
  int W_, H_;
  double h_;
  int y0_ = 0, y1_ = -1;  // the strip's rows
};

// A joined polyline (screen points, one per frame of the root's path: mostly under a pixel apart)
// as the steps of a coarser one whose every dropped point lies within kPathTolerance pixels of
// its chord (and not past the chord's ends): the union of the coarse capsules then differs from
// the fine one only within that distance of its edge, below the coverage samples' 1/16 pixel,
// while PathCoverage::add runs per step (it was a fifth of a frame's drawing with every frame's
// step). Greedy, one pass: the directions from the chord's start that keep every point so far
// within the tolerance narrow to an interval; the chord ends at the last point inside it.
constexpr double kPathTolerance = 1.0 / 32;

void simplify_run(const std::vector<std::array<double, 2>>& pts, std::vector<PathCoverage::Step>& steps) {
  if (pts.size() < 2) return;
  const double tol = kPathTolerance;
  size_t s = 0;  // the chord's start
  bool joined = false;
  while (s + 1 < pts.size()) {
    // Directions (angles relative to `ref`) from pts[s] within tol of every point so far.
    double ref = 0, lo = -HUGE_VAL, hi = HUGE_VAL, reach = 0;  // reach: the farthest point so far
    bool has_ref = false;
    size_t e = s + 1;  // the last point the chord may end at
    for (size_t k = s + 1; k < pts.size(); ++k) {
      const double dx = pts[k][0] - pts[s][0], dy = pts[k][1] - pts[s][1], d = std::sqrt(dx * dx + dy * dy);
      if (d <= tol) {  // a chord this short: every point so far must be as near its start
        if (reach > tol) break;
        e = k, reach = std::max(reach, d);
        continue;
      }
      if (!has_ref) ref = std::atan2(dy, dx), has_ref = true;
      const double ang = std::remainder(std::atan2(dy, dx) - ref, 2 * M_PI);
      // pts[k] ends the chord when the direction to it keeps every point before within tol of
      // the line and none of them is farther from the start.
      if (ang < lo || ang > hi || d < reach) break;
      e = k;
      const double half = std::asin(tol / d);
      lo = std::max(lo, ang - half), hi = std::min(hi, ang + half);
      reach = d;
    }
    steps.push_back({pts[s], pts[e], joined});
    joined = true;
    s = e;
  }
}

// The floor: grid lines every 0.5 m around the camera's target, out to 9 m, made of 0.25 m
// pieces whose alpha fades with the piece's distance from the target (base * fade^2); and the
// root's path on the ground, all of it faint and the part walked so far stronger.
//
// Grid lines go straight onto the pixels (stroke_grid_line; cairo took thousands of calls per
// frame, one per piece, most of the frame's time), and so does the root's path (PathCoverage).
// What cannot touch the frame is skipped (off_frame).
void draw_ground(cairo_t* cr, const Scene& sc, const Camera& cam, int64_t t) {
  const V3& c = sc.follow[size_t(t)];
  const double step = 0.5, range = 9.0, piece = 0.25;
  const int n_pieces = int(std::lround(2 * range / piece));
  const double gx = std::round(c[0] / step) * step, gy = std::round(c[1] / step) * step;
  cairo_surface_t* target = cairo_get_target(cr);
  cairo_surface_flush(target);
  auto* px = reinterpret_cast<uint32_t*>(cairo_image_surface_get_data(target));
  const int stride_px = cairo_image_surface_get_stride(target) / 4;
  std::vector<double> alpha(static_cast<size_t>(n_pieces)), s, piece_alpha;
  for (int axis = 0; axis < 2; ++axis) {
    for (double k = -range; k <= range + 1e-9; k += step) {
      const double line = (axis == 0 ? gx : gy) + k;
      const bool major = std::abs(std::remainder(line, 1.0)) < 1e-6;
      const double width = (major ? 1.3 : 0.8) * sc.s;
      const double start = (axis == 0 ? gy : gx) - range;
      auto point = [&](int i) {  // the start of piece i (the end of piece i - 1)
        const double along = start + piece * i;
        return axis == 0 ? V3{line, along, 0} : V3{along, line, 0};
      };
      int first = n_pieces, last = -1;  // the visible pieces
      for (int i = 0; i < n_pieces; ++i) {
        const V3 mid = 0.5 * (point(i) + point(i + 1));
        const double ex = mid[0] - c[0], ey = mid[1] - c[1];  // (std::hypot is many times slower)
        const double fade = std::clamp(1 - std::sqrt(ex * ex + ey * ey) / range, 0.0, 1.0);
        alpha[size_t(i)] = (major ? 0.55 : 0.3) * fade * fade;
        if (alpha[size_t(i)] >= kFaintest) first = std::min(first, i), last = i;
      }
      if (last < 0) continue;
      std::array<double, 2> pa, pb;
      if (!clip_segment(cam, point(first), point(last + 1), pa, pb)) continue;
      if (off_frame(sc, pa, pb, width)) continue;
      // Piece ends as distances from pa along the line (perspective keeps their order); ends
      // behind the near plane are where the clipped line starts or ends.
      const double dx = pb[0] - pa[0], dy = pb[1] - pa[1], len = std::hypot(dx, dy);
      if (len < 1e-9) continue;
      const bool start_clipped = cam.to_cam(point(first))[2] < kNear;
      s.clear(), piece_alpha.clear();
      for (int i = first; i <= last + 1; ++i) {
        const V3 q = cam.to_cam(point(i));
        double d = start_clipped ? 0.0 : len;
        if (q[2] >= kNear) {
          const auto p = cam.screen(q);
          d = std::clamp(((p[0] - pa[0]) * dx + (p[1] - pa[1]) * dy) / len, 0.0, len);
        }
        s.push_back(i == first ? 0.0 : i == last + 1 ? len : d);
        if (i <= last) piece_alpha.push_back(alpha[size_t(i)]);
      }
      stroke_grid_line(px, stride_px, sc, pa, pb, width, s, piece_alpha);
    }
  }
  std::vector<PathCoverage::Step> steps;
  std::vector<std::array<double, 2>> run;  // the screen points of one joined run of steps
  for (int pass = 0; pass < 2; ++pass) {
    const int64_t end = pass == 0 ? sc.m.frames : t + 1;
    const double width = (pass == 0 ? 1.5 : 2.2) * sc.s;
    steps.clear(), run.clear();
    for (int64_t u = 0; u + 1 < end; ++u) {
      const V3 p0 = joint_at(sc.m, u, 0), p1 = joint_at(sc.m, u + 1, 0);
      std::array<double, 2> pa, pb;
      const bool drawn =
          clip_segment(cam, {p0[0], p0[1], 0.003}, {p1[0], p1[1], 0.003}, pa, pb) && !off_frame(sc, pa, pb, width);
      if (!run.empty() && (!drawn || pa != run.back())) simplify_run(run, steps), run.clear();
      if (!drawn) continue;
      if (run.empty()) run.push_back(pa);
      run.push_back(pb);
    }
    simplify_run(run, steps);
    PathCoverage(sc, width).draw(steps, px, stride_px, pass == 0 ? kGrid : kMuted, pass == 0 ? 0.35 : 0.75);
  }
  cairo_surface_mark_dirty(target);
  // A soft shadow under the pelvis, larger when it is low: a radial gradient on the ellipse
  // that the ground circle projects to.
  const V3 pel = joint_at(sc.m, t, 0);
  const double r = 0.45 * (1 + 0.5 * std::max(0.0, 1.0 - pel[2]));
  const V3 q0 = cam.to_cam({pel[0], pel[1], 0.005});
  V3 across = cross(cam.fwd, {0, 0, 1});
  across = normalized(across);
  const V3 along = normalized(cross({0, 0, 1}, across));
  const V3 qx = cam.to_cam(V3{pel[0], pel[1], 0.005} + r * across);
  const V3 qa = cam.to_cam(V3{pel[0], pel[1], 0.005} + r * along);
  const V3 qb = cam.to_cam(V3{pel[0], pel[1], 0.005} - r * along);
  if (q0[2] > kNear && qx[2] > kNear && qa[2] > kNear && qb[2] > kNear) {
    const auto c0 = cam.screen(q0), cx = cam.screen(qx), ca = cam.screen(qa), cb = cam.screen(qb);
    const double rx = std::hypot(cx[0] - c0[0], cx[1] - c0[1]);
    const double ry = std::max(0.5, std::abs(ca[1] - cb[1]) / 2);
    if (rx > 0.5) {
      cairo_save(cr);
      cairo_translate(cr, c0[0], (ca[1] + cb[1]) / 2);
      cairo_scale(cr, rx, ry);
      cairo_pattern_t* g = cairo_pattern_create_radial(0, 0, 0, 0, 0, 1);
      cairo_pattern_add_color_stop_rgba(g, 0, 0.06, 0.09, 0.16, 0.30);
      cairo_pattern_add_color_stop_rgba(g, 0.5, 0.06, 0.09, 0.16, 0.14);
      cairo_pattern_add_color_stop_rgba(g, 1, 0.06, 0.09, 0.16, 0);
      cairo_arc(cr, 0, 0, 1, 0, 2 * M_PI);
      cairo_set_source(cr, g);
      cairo_fill(cr);
      cairo_pattern_destroy(g);
      cairo_restore(cr);
    }
  }
}

void draw_figure(cairo_t* cr, const Scene& sc, const Camera& cam, int64_t t) {
  struct Item {
    double depth;
    int kind;  // 0 bone, 1 joint, 2 head
    int j;
  };
  std::array<V3, body::kNumJoints> cj;
  for (int j = 0; j < body::kNumJoints; ++j) cj[size_t(j)] = cam.to_cam(joint_at(sc.m, t, j));
  const V3 neck = joint_at(sc.m, t, body::kNeck), headj = joint_at(sc.m, t, body::kHead);
  const V3 head = cam.to_cam(headj + 0.07 * normalized(headj - neck));
  std::vector<Item> items;
  for (int j = 0; j < body::kNumJoints; ++j) {
    items.push_back({cj[size_t(j)][2], 1, j});
    if (const int p = body::kParents[size_t(j)]; p >= 0)
      items.push_back({(cj[size_t(j)][2] + cj[size_t(p)][2]) / 2 + 1e-4, 0, j});
  }
  items.push_back({head[2] - 0.05, 2, body::kHead});
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.depth > b.depth; });

  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  const double bone_r = 0.024, joint_r = 0.036, head_r = 0.1, rim = 1.2 * sc.s;
  for (const auto& it : items) {
    const int sd = side_of(it.j);
    if (it.kind == 0) {
      const int p = body::kParents[size_t(it.j)];
      V3 a = cj[size_t(it.j)], b = cj[size_t(p)];
      if (a[2] < kNear || b[2] < kNear) continue;
      const auto pa = cam.screen(a), pb = cam.screen(b);
      const double w = 2 * bone_r * cam.focal / ((a[2] + b[2]) / 2);
      set(cr, kSideDark[size_t(sd)]);
      cairo_set_line_width(cr, w + 2 * rim);
      cairo_move_to(cr, pa[0], pa[1]);
      cairo_line_to(cr, pb[0], pb[1]);
      cairo_stroke(cr);
      set(cr, kSide[size_t(sd)]);
      cairo_set_line_width(cr, w);
      cairo_move_to(cr, pa[0], pa[1]);
      cairo_line_to(cr, pb[0], pb[1]);
      cairo_stroke(cr);
    } else {
      const V3& c = it.kind == 2 ? head : cj[size_t(it.j)];
      if (c[2] < kNear) continue;
      const auto p = cam.screen(c);
      const double r = (it.kind == 2 ? head_r : joint_r) * cam.focal / c[2];
      cairo_arc(cr, p[0], p[1], r + rim, 0, 2 * M_PI);
      set(cr, kSideDark[size_t(sd)]);
      cairo_fill(cr);
      // A light from the upper left: a radial gradient gives the spheres some volume.
      const Rgb& base = kSide[size_t(sd)];
      cairo_pattern_t* g = cairo_pattern_create_radial(p[0] - 0.35 * r, p[1] - 0.35 * r, 0.1 * r, p[0], p[1], r);
      cairo_pattern_add_color_stop_rgb(g, 0, std::min(1.0, base.r + 0.3), std::min(1.0, base.g + 0.3),
                                       std::min(1.0, base.b + 0.3));
      cairo_pattern_add_color_stop_rgb(g, 1, base.r, base.g, base.b);
      cairo_arc(cr, p[0], p[1], r, 0, 2 * M_PI);
      cairo_set_source(cr, g);
      cairo_fill(cr);
      cairo_pattern_destroy(g);
    }
  }
}

// The overlay's text, measured (fit_text, extents) on a context with the overlay's font. A frame
// drawn from scratch measures it every time; the video pipeline measures it once per action and
// per timeline segment (Texts) and looks it up, with the same results.
constexpr double kCaptionFont = 20, kLabelFont = 11;

void select_overlay_font(cairo_t* cr) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
}

// The caption of action `act`: "2 / 3" and the prompt cut to what fits beside it.
struct Caption {
  std::string step, text;
  double step_w = 0, text_w = 0;
};

Caption measure_caption(cairo_t* cr, const Scene& sc, int act) {
  const double s = sc.s, fs = kCaptionFont * s, pad = 12 * s, gap = 10 * s;
  const size_t n_act = std::max<size_t>(1, sc.m.texts.size());
  Caption c;
  cairo_text_extents_t e;
  c.step = std::to_string(act + 1) + " / " + std::to_string(n_act);
  cairo_set_font_size(cr, fs * 0.68);
  cairo_text_extents(cr, c.step.c_str(), &e);
  c.step_w = e.x_advance;
  cairo_set_font_size(cr, fs);
  c.text = fit_text(cr, sc.m.texts[size_t(act)], sc.W - 2 * 16 * s - 2 * pad - c.step_w - gap);
  cairo_text_extents(cr, c.text.c_str(), &e);
  c.text_w = e.x_advance;
  return c;
}

// Timeline geometry: one segment per prompt, its width by duration.
struct Timeline {
  double bx, bw, by, bar_h;
  std::vector<int64_t> lens;
  Timeline(const Scene& sc) {
    const double s = sc.s, margin = 16 * s;
    bar_h = 24 * s;
    bx = margin, bw = sc.W - 2 * margin, by = sc.H - margin - bar_h;
    lens = sc.m.lengths;
    if (lens.empty()) lens = {sc.m.frames};
  }
  std::array<double, 2> segment(const Scene& sc, size_t i) const {
    const double gap = 3 * sc.s, T = double(sc.m.frames);
    return {bx + bw * double(sc.starts[i]) / T + (i ? gap / 2 : 0),
            bx + bw * double(sc.starts[i] + lens[i]) / T - (i + 1 < lens.size() ? gap / 2 : 0)};
  }
};

std::string measure_label(cairo_t* cr, const Scene& sc, size_t i, double seg_w) {
  cairo_set_font_size(cr, kLabelFont * sc.s);
  return fit_text(cr, std::to_string(i + 1) + ". " + sc.m.texts[i], seg_w - 12 * sc.s);
}

// The overlay's measured text for every action and segment of one video.
struct Texts {
  std::vector<Caption> captions;    // by action
  std::vector<std::string> labels;  // by timeline segment ("" where none is drawn)
};

// `texts`: the measured text (the video pipeline) or null (measure here, as a lone frame does).
void draw_overlay(cairo_t* cr, const Scene& sc, int64_t t, const Texts* texts) {
  const auto& m = sc.m;
  const double s = sc.s, W = sc.W;
  select_overlay_font(cr);
  const int act = m.action_at(t);
  cairo_text_extents_t e;

  // Caption: "2 / 3  turn and squat" in a rounded box at the top.
  if (!m.texts.empty()) {
    const Caption c = texts ? texts->captions[size_t(act)] : measure_caption(cr, sc, act);
    const double fs = kCaptionFont * s, pad = 12 * s, gap = 10 * s, box_h = fs * 1.9;
    const double box_w = 2 * pad + c.step_w + gap + c.text_w;
    const double x = (W - box_w) / 2, y = 14 * s;
    rounded_rect(cr, x + 1.5 * s, y + 2 * s, box_w, box_h, 10 * s);
    cairo_set_source_rgba(cr, 0.06, 0.09, 0.16, 0.10);
    cairo_fill(cr);
    rounded_rect(cr, x, y, box_w, box_h, 10 * s);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
    cairo_fill(cr);
    const double base = y + box_h / 2 + fs * 0.36;
    cairo_set_font_size(cr, fs * 0.68);
    set(cr, kAccent);
    cairo_move_to(cr, x + pad, base);
    cairo_show_text(cr, c.step.c_str());
    cairo_set_font_size(cr, fs);
    set(cr, kInk);
    cairo_move_to(cr, x + pad + c.step_w + gap, base);
    cairo_show_text(cr, c.text.c_str());
  }

  // Timeline: one segment per prompt (width by duration), the played part filled, a playhead.
  const Timeline tl(sc);
  const double bx = tl.bx, bw = tl.bw, by = tl.by, bar_h = tl.bar_h;
  const double T = double(m.frames);
  const auto& lens = tl.lens;
  for (size_t i = 0; i < lens.size(); ++i) {
    const auto [x0, x1] = tl.segment(sc, i);
    if (x1 - x0 < 1) continue;
    const bool cur = int(i) == act;
    rounded_rect(cr, x0, by, x1 - x0, bar_h, 6 * s);
    if (cur)
      cairo_set_source_rgb(cr, 0.984, 0.839, 0.78);
    else
      cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
    cairo_fill_preserve(cr);
    cairo_save(cr);
    cairo_clip(cr);
    const double played = std::clamp((double(t) + 1 - double(sc.starts[i])) / double(lens[i]), 0.0, 1.0);
    cairo_rectangle(cr, x0, by, (x1 - x0) * played, bar_h);
    cairo_set_source_rgba(cr, kAccent.r, kAccent.g, kAccent.b, cur ? 0.45 : 0.25);
    cairo_fill(cr);
    if (i < m.texts.size()) {
      cairo_set_font_size(cr, kLabelFont * s);
      const std::string label = texts ? texts->labels[i] : measure_label(cr, sc, i, x1 - x0);
      set(cr, cur ? hex(0x7c2d12) : kMuted);
      cairo_move_to(cr, x0 + 6 * s, by + bar_h / 2 + 4 * s);
      cairo_show_text(cr, label.c_str());
    }
    cairo_restore(cr);
  }
  const double px = bx + bw * (double(t) + 0.5) / T;
  cairo_set_line_width(cr, 2 * s);
  set(cr, kInk);
  cairo_move_to(cr, px, by - 4 * s);
  cairo_line_to(cr, px, by + bar_h + 4 * s);
  cairo_stroke(cr);

  // Time, and a small label.
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f / %.2f s", double(t) / m.fps, T / m.fps);
  cairo_set_font_size(cr, 12 * s);
  cairo_text_extents(cr, buf, &e);
  set(cr, kMuted);
  cairo_move_to(cr, bx + bw - e.x_advance, by - 8 * s);
  cairo_show_text(cr, buf);
  cairo_move_to(cr, bx, by - 8 * s);
  cairo_show_text(cr, "teach");
}

void check_options(const RenderOptions& o) {
  if (o.width < 64 || o.width > 7680 || o.width % 2 || o.height < 64 || o.height > 4320 || o.height % 2)
    throw Error("render: size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                " is not allowed (even width 64..7680 and height 64..4320)");
}

// What the video pipeline draws or measures once per video instead of once per frame: the
// background (it does not move with the camera) and the overlay's text. The floor grid, the
// root's path and the shadow move with the camera, so they are drawn in every frame.
struct Prepared {
  std::vector<uint8_t> background;  // draw_background's pixels, ARGB32 rows of W * 4 bytes
  Texts texts;
};

void check_cairo(cairo_t* cr) {
  if (const cairo_status_t st = cairo_status(cr); st != CAIRO_STATUS_SUCCESS)
    throw Error(std::string("render: cairo: ") + cairo_status_to_string(st));
}

// An image surface on `px` (W * H * 4 bytes): ARGB32 rows of W * 4 bytes, cairo's stride for it.
cairo_surface_t* surface_on(uint8_t* px, const Scene& sc) {
  if (cairo_format_stride_for_width(CAIRO_FORMAT_ARGB32, sc.W) != sc.W * 4)
    throw Error("render: unexpected cairo stride for width " + std::to_string(sc.W));
  cairo_surface_t* surf = cairo_image_surface_create_for_data(px, CAIRO_FORMAT_ARGB32, sc.W, sc.H, sc.W * 4);
  if (const cairo_status_t st = cairo_surface_status(surf); st != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(surf);
    throw Error(std::string("render: cairo: ") + cairo_status_to_string(st));
  }
  return surf;
}

Prepared prepare(const Scene& sc) {
  Prepared p;
  p.background.assign(size_t(sc.W) * size_t(sc.H) * 4, 0);
  cairo_surface_t* surf = surface_on(p.background.data(), sc);
  cairo_t* cr = cairo_create(surf);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_BEST);
  draw_background(cr, sc);
  select_overlay_font(cr);
  for (size_t a = 0; a < sc.m.texts.size(); ++a) p.texts.captions.push_back(measure_caption(cr, sc, int(a)));
  const Timeline tl(sc);
  for (size_t i = 0; i < tl.lens.size(); ++i) {
    const auto [x0, x1] = tl.segment(sc, i);
    p.texts.labels.push_back(x1 - x0 >= 1 && i < sc.m.texts.size() ? measure_label(cr, sc, i, x1 - x0) : "");
  }
  try {
    check_cairo(cr);
  } catch (...) {
    cairo_destroy(cr);
    cairo_surface_destroy(surf);
    throw;
  }
  cairo_destroy(cr);
  cairo_surface_flush(surf);
  cairo_surface_destroy(surf);
  return p;
}

// Draws frame t on `surf` (zeroed, or anything when `pre` is given): from scratch when `pre` is
// null (the reference: what render_frame and write_frame_png show), else from what `pre` holds.
// Both give the same pixels (tests/io/test_render.cpp checks every frame of a video).
void draw_frame_on(cairo_surface_t* surf, const Scene& sc, int64_t t, const Prepared* pre) {
  if (pre) {
    cairo_surface_flush(surf);
    std::memcpy(cairo_image_surface_get_data(surf), pre->background.data(), pre->background.size());
    cairo_surface_mark_dirty(surf);
  }
  cairo_t* cr = cairo_create(surf);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_BEST);
  const Camera cam = sc.camera(t);
  if (!pre) draw_background(cr, sc);
  draw_ground(cr, sc, cam, t);
  draw_figure(cr, sc, cam, t);
  draw_overlay(cr, sc, t, pre ? &pre->texts : nullptr);
  try {
    check_cairo(cr);
  } catch (...) {
    cairo_destroy(cr);
    throw;
  }
  cairo_destroy(cr);
  cairo_surface_flush(surf);
}

// Cairo's ARGB32 words in `px` as B, G, R, A bytes (already so on a little-endian machine).
void to_bgra(uint8_t* px, size_t bytes) {
  if constexpr (std::endian::native != std::endian::little) {
    for (size_t i = 0; i + 4 <= bytes; i += 4) {
      uint32_t p;
      std::memcpy(&p, px + i, 4);
      px[i] = uint8_t(p & 255), px[i + 1] = uint8_t((p >> 8) & 255), px[i + 2] = uint8_t((p >> 16) & 255),
      px[i + 3] = uint8_t(p >> 24);
    }
  }
}

// Frame t from scratch (the reference) as BGRA bytes.
std::vector<uint8_t> reference_frame(const Scene& sc, int64_t t) {
  std::vector<uint8_t> px(size_t(sc.W) * size_t(sc.H) * 4, 0);
  cairo_surface_t* surf = surface_on(px.data(), sc);
  try {
    draw_frame_on(surf, sc, t, nullptr);
  } catch (...) {
    cairo_surface_destroy(surf);
    throw;
  }
  cairo_surface_destroy(surf);
  to_bgra(px.data(), px.size());
  return px;
}

// Frame t from `pre` into `px` (W * H * 4 bytes) as BGRA bytes.
void prepared_frame(uint8_t* px, const Scene& sc, const Prepared& pre, int64_t t) {
  cairo_surface_t* surf = surface_on(px, sc);
  try {
    draw_frame_on(surf, sc, t, &pre);
  } catch (...) {
    cairo_surface_destroy(surf);
    throw;
  }
  cairo_surface_destroy(surf);
  to_bgra(px, size_t(sc.W) * size_t(sc.H) * 4);
}

// The layout ffmpeg reads from the pipe: BGRA (GIF: its palette filters want RGB) or yuv420p
// (MP4: converted here on the drawing threads, so that ffmpeg's one conversion thread is not the
// bottleneck and 2.7 times fewer bytes cross the pipe).
enum class PipeFormat { bgra, yuv420p };

size_t pipe_bytes(const Scene& sc, PipeFormat f) {
  const size_t n = size_t(sc.W) * size_t(sc.H);
  return f == PipeFormat::bgra ? 4 * n : n + n / 2;
}

// Draws frames index(0), ..., index(n - 1) on `threads` threads and hands them to `sink` in
// that order while the next ones are drawn. Each worker takes the next frame nobody has taken
// and draws it into one of 2 x threads slots (frame i in slot i mod slots); it waits while that
// slot still holds a frame that `sink` has not had. `sink` returns false to stop early;
// `on_handed(k)` runs after the k-th frame went to `sink`. A drawing error is rethrown here.
void draw_in_order(const Scene& sc, const Prepared& pre, int64_t n, const std::function<int64_t(int64_t)>& index,
                   int threads, PipeFormat format, const std::function<bool(const uint8_t*, size_t)>& sink,
                   const std::function<void(int64_t)>& on_handed) {
  const size_t bytes = pipe_bytes(sc, format);
  // Frame index(i) into `out` (pipe_bytes), `px` the BGRA scratch.
  auto frame = [&](int64_t i, std::vector<uint8_t>& px, std::vector<uint8_t>& out) {
    px.resize(size_t(sc.W) * size_t(sc.H) * 4);
    prepared_frame(px.data(), sc, pre, index(i));
    if (format == PipeFormat::yuv420p) {
      out.resize(bytes);
      bgra_to_yuv420p(px.data(), sc.W, sc.H, out.data());
    }
    return format == PipeFormat::bgra ? px.data() : out.data();
  };
  const int workers = int(std::clamp<int64_t>(threads, 1, std::max<int64_t>(1, n)));
  if (workers == 1) {
    std::vector<uint8_t> px, out;
    for (int64_t i = 0; i < n; ++i) {
      if (!sink(frame(i, px, out), bytes)) return;
      if (on_handed) on_handed(i + 1);
    }
    return;
  }
  struct Slot {
    std::vector<uint8_t> px, out;
    const uint8_t* data = nullptr;  // px or out
    int64_t frame = -1;             // the frame the slot holds once drawn
    std::exception_ptr error;
  };
  const int64_t n_slots = 2 * int64_t(workers);
  std::vector<Slot> slots(static_cast<size_t>(n_slots));
  std::mutex mu;
  std::condition_variable drawn, freed;
  int64_t next = 0, handed = 0;
  bool stop = false;
  auto work = [&] {
    for (;;) {
      int64_t i = 0;
      {
        std::unique_lock lk(mu);
        freed.wait(lk, [&] { return stop || next >= n || next < handed + n_slots; });
        if (stop || next >= n) return;
        i = next++;
      }
      Slot& s = slots[size_t(i % n_slots)];
      std::exception_ptr error;
      try {
        s.data = frame(i, s.px, s.out);
      } catch (...) {
        error = std::current_exception();
      }
      {
        std::lock_guard lk(mu);
        s.frame = i;
        s.error = error;
      }
      drawn.notify_all();
    }
  };
  std::vector<std::thread> pool;
  struct Join {
    std::vector<std::thread>& pool;
    std::mutex& mu;
    bool& stop;
    std::condition_variable& freed;
    ~Join() {
      {
        std::lock_guard lk(mu);
        stop = true;
      }
      freed.notify_all();
      for (auto& th : pool) th.join();
    }
  } join{pool, mu, stop, freed};
  for (int w = 0; w < workers; ++w) pool.emplace_back(work);
  for (int64_t i = 0; i < n; ++i) {
    Slot& s = slots[size_t(i % n_slots)];
    {
      std::unique_lock lk(mu);
      drawn.wait(lk, [&] { return s.frame == i; });
    }
    if (s.error) std::rethrow_exception(s.error);
    if (!sink(s.data, bytes)) return;
    {
      std::lock_guard lk(mu);
      handed = i + 1;
    }
    freed.notify_all();
    if (on_handed) on_handed(i + 1);
  }
}

std::string lower_ext(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  for (auto& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

std::string fmt_double(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::vector<uint8_t> render_frame_cairo(const body::MotionResult& m, int64_t frame, const RenderOptions& opts) {
  body::validate(m);
  check_options(opts);
  if (frame < 0 || frame >= m.frames)
    throw Error("render: frame " + std::to_string(frame) + " is outside 0.." + std::to_string(m.frames - 1));
  const Scene sc(m, opts.width, opts.height);
  return reference_frame(sc, frame);
}

void write_frame_png_cairo(const std::filesystem::path& out, const body::MotionResult& m, int64_t frame,
                           const RenderOptions& opts) {
  body::validate(m);
  check_options(opts);
  if (frame < 0 || frame >= m.frames)
    throw Error("render: frame " + std::to_string(frame) + " is outside 0.." + std::to_string(m.frames - 1));
  const Scene sc(m, opts.width, opts.height);
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, sc.W, sc.H);
  try {
    draw_frame_on(surf, sc, frame, nullptr);
  } catch (...) {
    cairo_surface_destroy(surf);
    throw;
  }
  write_file_atomic_via(out, [&](const std::filesystem::path& tmp) {
    const cairo_status_t st = cairo_surface_write_to_png(surf, tmp.c_str());
    if (st != CAIRO_STATUS_SUCCESS) {
      cairo_surface_destroy(surf);
      surf = nullptr;
      throw Error("render: cannot write " + out.string() + ": " + cairo_status_to_string(st));
    }
  });
  if (surf) cairo_surface_destroy(surf);
}

// libx264's settings, chosen by measurement on the 64 s example (bench/render.sh; the table in
// bench/RESULTS.md, "Video rendering"): superfast with veryfast's 10-frame lookahead and
// macroblock tree, which superfast turns off (without them the file is 2.3 times larger; the
// frames are mostly still background). About half of veryfast's and a sixth of medium's encoding
// time for a file 14 % larger than medium's, SSIM 0.994 against the drawn frames (medium 0.997).
constexpr std::array<const char*, 6> kX264 = {"-preset", "superfast",    "-crf",
                                              "18",      "-x264-params", "rc-lookahead=10:mbtree=1"};

void render_video_cairo(const std::filesystem::path& out, const body::MotionResult& m, const RenderOptions& opts) {
  const std::string ext = lower_ext(out);
  if (ext != ".mp4" && ext != ".gif") throw Error("render: " + out.string() + ": the output must end in .mp4 or .gif");
  body::validate(m);
  check_options(opts);
  const Scene sc(m, opts.width, opts.height);
  const Prepared pre = prepare(sc);
  const int threads = opts.threads > 0 ? opts.threads : default_threads();
  const PipeFormat format = ext == ".mp4" ? PipeFormat::yuv420p : PipeFormat::bgra;
  const std::vector<std::string> input = {
      "-hide_banner", "-loglevel",
      "error",        "-y",
      "-f",           "rawvideo",
      "-pix_fmt",     format == PipeFormat::bgra ? "bgra" : "yuv420p",
      "-s",           std::to_string(opts.width) + "x" + std::to_string(opts.height),
      "-framerate",   fmt_double(m.fps),
      "-i",           "pipe:0",
      "-an"};
  // GIF: a first pass over up to 24 sample frames for the palette.
  const int64_t samples = ext == ".gif" ? std::min<int64_t>(24, m.frames) : 0;
  std::optional<Progress> bar;
  if (opts.progress) bar.emplace("render " + out.filename().string(), samples + m.frames, Progress::Output::tty_only);
  int64_t done_before = 0;  // frames of earlier passes, for the bar
  auto frames = [&](int64_t n, const std::function<int64_t(int64_t)>& index) {
    return [&, n, index](const Sink& sink) {
      draw_in_order(sc, pre, n, index, threads, format, sink, [&](int64_t k) {
        if (bar) bar->update(done_before + k);
      });
      done_before += n;
    };
  };
  const std::string what = "on " + out.string();
  write_file_atomic_via(out, [&](const std::filesystem::path& tmp) {
    std::vector<std::string> args = input;
    if (ext == ".mp4") {
      for (const char* a : {"-c:v", "libx264"}) args.push_back(a);
      args.insert(args.end(), kX264.begin(), kX264.end());
      for (const char* a : {"-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4"}) args.push_back(a);
      args.push_back(tmp.string());
      run_ffmpeg(opts.ffmpeg, args, frames(m.frames, [](int64_t t) { return t; }), what);
      return;
    }
    // GIF, pass 1: one palette from up to 24 frames spread over the motion (streamed, so that
    // no pass holds all frames in memory); pass 2: every frame with that palette.
    TempFileGuard palette{temp_path_for(out.parent_path() / (out.filename().string() + ".palette.png"))};
    std::vector<std::string> a1 = input;
    for (const char* a :
         {"-vf", "palettegen=max_colors=256:stats_mode=full", "-frames:v", "1", "-update", "1", "-f", "image2"})
      a1.push_back(a);
    a1.push_back(palette.p.string());
    run_ffmpeg(opts.ffmpeg, a1,
               frames(samples, [&](int64_t i) { return samples > 1 ? i * (m.frames - 1) / (samples - 1) : 0; }),
               what + " (palette)");
    std::vector<std::string> a2 = input;
    a2.pop_back();  // "-an" goes after the second input
    a2.push_back("-i");
    a2.push_back(palette.p.string());
    for (const char* a : {"-an", "-lavfi", "[0:v][1:v]paletteuse=dither=bayer:bayer_scale=4:diff_mode=rectangle",
                          "-loop", "0", "-f", "gif"})
      a2.push_back(a);
    a2.push_back(tmp.string());
    run_ffmpeg(opts.ffmpeg, a2, frames(m.frames, [](int64_t t) { return t; }), what);
  });
  if (bar) bar->finish();
}

constexpr MediaBackend kBackend = {&render_video_cairo, &render_frame_cairo, &write_frame_png_cairo};

}  // namespace
}  // namespace teach::render

extern "C" __attribute__((visibility("default"))) const teach::render::MediaBackend* teach_media_backend_v1() {
  return &teach::render::kBackend;
}
