#include "teach/render/yuv.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace teach::render {
namespace {

// BGRA (opaque) to yuv420p as ffmpeg's default conversion makes it: BT.601, limited range
// (Y 16..235, Cb/Cr 16..240), each chroma sample from the mean colour of its 2 x 2 pixels.
// In 16.16 fixed point (the rounding of the exact formulas but for about one value in a
// thousand, one level off). The AVX2 version (8 pixels a step) computes the same integers.
struct YuvCoefficients {
  int32_t yr, yg, yb, ur, ug, ub, vr, vg, vb;
  static constexpr int32_t half = 1 << 15;
  YuvCoefficients() {
    constexpr double kr = 0.299, kb = 0.114, kg = 1 - kr - kb, ys = 219.0 / 255, cs = 224.0 / 255;
    auto fix = [](double v) { return int32_t(std::lround(v * 65536)); };
    // Y = 16 + ys (kr R + kg G + kb B); Cb = 128 + cs (B - luma) / (2 (1 - kb)); Cr likewise.
    yr = fix(ys * kr), yg = fix(ys * kg), yb = fix(ys * kb);
    const double cb = cs / (2 * (1 - kb)), cr = cs / (2 * (1 - kr));
    ur = fix(-cb * kr), ug = fix(-cb * kg), ub = fix(cb * (1 - kb));
    vr = fix(cr * (1 - kr)), vg = fix(-cr * kg), vb = fix(-cr * kb);
  }
};

// Rows [y0, y1) of luma and chroma rows [c0, c1) from x = x0 on (the part the AVX2 version left).
void yuv420p_rows(const YuvCoefficients& k, const uint8_t* bgra, size_t w, size_t h, uint8_t* out, size_t x0,
                  size_t cx0) {
  uint8_t* Y = out;
  uint8_t* U = out + w * h;
  uint8_t* V = U + (w / 2) * (h / 2);
  const size_t cw = w / 2;
  const int32_t half = YuvCoefficients::half;
  for (size_t y = 0; y < h; ++y) {
    const uint8_t* __restrict row = bgra + y * w * 4;
    uint8_t* __restrict o = Y + y * w;
    for (size_t x = x0; x < w; ++x) {
      const int32_t b = row[4 * x], g = row[4 * x + 1], r = row[4 * x + 2];
      o[x] = uint8_t(16 + ((k.yr * r + k.yg * g + k.yb * b + half) >> 16));
    }
  }
  // Chroma from the sum of 2 x 2 pixels (four times the mean: the coefficients take a quarter).
  for (size_t y = 0; y < h / 2; ++y) {
    const uint8_t* __restrict r0 = bgra + 2 * y * w * 4;
    const uint8_t* __restrict r1 = r0 + w * 4;
    uint8_t* __restrict ou = U + y * cw;
    uint8_t* __restrict ov = V + y * cw;
    for (size_t x = cx0; x < cw; ++x) {
      const int32_t b = r0[8 * x] + r0[8 * x + 4] + r1[8 * x] + r1[8 * x + 4];
      const int32_t g = r0[8 * x + 1] + r0[8 * x + 5] + r1[8 * x + 1] + r1[8 * x + 5];
      const int32_t r = r0[8 * x + 2] + r0[8 * x + 6] + r1[8 * x + 2] + r1[8 * x + 6];
      const int32_t u = (k.ur * r + k.ug * g + k.ub * b + 4 * half) >> 18;
      const int32_t v = (k.vr * r + k.vg * g + k.vb * b + 4 * half) >> 18;
      ou[x] = uint8_t(std::clamp(128 + u, 0, 255));
      ov[x] = uint8_t(std::clamp(128 + v, 0, 255));
    }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// 4 vectors of 8 x 32-bit lanes (0..255 after saturation) -> 32 bytes in order (the packs work
// on each 128-bit half, the permute undoes their interleaving).
__attribute__((target("avx2"), always_inline)) inline __m256i pack4(__m256i a, __m256i b, __m256i c, __m256i d) {
  return _mm256_permutevar8x32_epi32(_mm256_packus_epi16(_mm256_packs_epi32(a, b), _mm256_packs_epi32(c, d)),
                                     _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
}

// The same integers, 32 luma and 16 chroma samples a step; returns where the scalar tail starts
// (luma x, chroma x).
__attribute__((target("avx2"))) std::array<size_t, 2> yuv420p_avx2(const YuvCoefficients& k, const uint8_t* bgra,
                                                                   size_t w, size_t h, uint8_t* out) {
  uint8_t* Y = out;
  uint8_t* U = out + w * h;
  uint8_t* V = U + (w / 2) * (h / 2);
  const size_t cw = w / 2, xl = w / 32 * 32, xc = cw / 16 * 16;
  const __m256i byte = _mm256_set1_epi32(255), half = _mm256_set1_epi32(YuvCoefficients::half);
  const __m256i yr = _mm256_set1_epi32(k.yr), yg = _mm256_set1_epi32(k.yg), yb = _mm256_set1_epi32(k.yb);
  for (size_t y = 0; y < h; ++y) {
    const uint8_t* row = bgra + y * w * 4;
    uint8_t* o = Y + y * w;
    for (size_t x = 0; x < xl; x += 32) {
      __m256i l[4];
      for (int q = 0; q < 4; ++q) {
        const __m256i p = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row + 4 * (x + 8 * size_t(q))));
        const __m256i b = _mm256_and_si256(p, byte), g = _mm256_and_si256(_mm256_srli_epi32(p, 8), byte),
                      r = _mm256_and_si256(_mm256_srli_epi32(p, 16), byte);
        const __m256i s = _mm256_add_epi32(_mm256_add_epi32(_mm256_mullo_epi32(r, yr), _mm256_mullo_epi32(g, yg)),
                                           _mm256_add_epi32(_mm256_mullo_epi32(b, yb), half));
        l[q] = _mm256_add_epi32(_mm256_srli_epi32(s, 16), _mm256_set1_epi32(16));
      }
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + x), pack4(l[0], l[1], l[2], l[3]));
    }
  }
  const __m256i ur = _mm256_set1_epi32(k.ur), ug = _mm256_set1_epi32(k.ug), ub = _mm256_set1_epi32(k.ub);
  const __m256i vr = _mm256_set1_epi32(k.vr), vg = _mm256_set1_epi32(k.vg), vb = _mm256_set1_epi32(k.vb);
  const __m256i half4 = _mm256_set1_epi32(4 * YuvCoefficients::half), mid = _mm256_set1_epi32(128);
  for (size_t y = 0; y < h / 2; ++y) {
    const uint8_t* r0 = bgra + 2 * y * w * 4;
    const uint8_t* r1 = r0 + w * 4;
    for (size_t x = 0; x < xc; x += 16) {
      __m256i cu[2], cv[2];
      for (int q = 0; q < 2; ++q) {
        // 16 pixels of each row: sums of the two rows per channel, then of horizontal pairs
        // (hadd gives samples 0 1 4 5 | 2 3 6 7; the permute puts them in order).
        __m256i sum[3][2];
        for (int half_i = 0; half_i < 2; ++half_i) {
          const size_t px = 2 * (x + 8 * size_t(q)) + 8 * size_t(half_i);
          const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r0 + 4 * px));
          const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r1 + 4 * px));
          for (int ch = 0; ch < 3; ++ch) {
            const __m256i sh = _mm256_set1_epi64x(8 * ch);
            sum[ch][half_i] = _mm256_add_epi32(_mm256_and_si256(_mm256_srl_epi32(a, _mm256_castsi256_si128(sh)), byte),
                                               _mm256_and_si256(_mm256_srl_epi32(c, _mm256_castsi256_si128(sh)), byte));
          }
        }
        __m256i ch3[3];
        for (int ch = 0; ch < 3; ++ch)
          ch3[ch] = _mm256_permute4x64_epi64(_mm256_hadd_epi32(sum[ch][0], sum[ch][1]), 0xD8);
        const __m256i b = ch3[0], g = ch3[1], r = ch3[2];
        const __m256i u = _mm256_add_epi32(_mm256_mullo_epi32(r, ur), _mm256_mullo_epi32(g, ug));
        const __m256i v = _mm256_add_epi32(_mm256_mullo_epi32(r, vr), _mm256_mullo_epi32(g, vg));
        cu[q] = _mm256_add_epi32(
            mid, _mm256_srai_epi32(_mm256_add_epi32(u, _mm256_add_epi32(_mm256_mullo_epi32(b, ub), half4)), 18));
        cv[q] = _mm256_add_epi32(
            mid, _mm256_srai_epi32(_mm256_add_epi32(v, _mm256_add_epi32(_mm256_mullo_epi32(b, vb), half4)), 18));
      }
      // Saturating packs clamp to 0..255 as the scalar code does; U in the low 16 bytes, V high.
      const __m256i uv = pack4(cu[0], cu[1], cv[0], cv[1]);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(U + y * cw + x), _mm256_castsi256_si128(uv));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(V + y * cw + x), _mm256_extracti128_si256(uv, 1));
    }
  }
  return {xl, xc};
}
#endif

}  // namespace

void bgra_to_yuv420p(const uint8_t* bgra, int W, int H, uint8_t* out, YuvPath path) {
  static const YuvCoefficients k;
  const size_t w = size_t(W), h = size_t(H);
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && path == YuvPath::best) {
    const auto [xl, xc] = yuv420p_avx2(k, bgra, w, h, out);
    if (xl < w || xc < w / 2) yuv420p_rows(k, bgra, w, h, out, xl, xc);
    return;
  }
#endif
  yuv420p_rows(k, bgra, w, h, out, 0, 0);
}

}  // namespace teach::render
