// One SIMD vector of floats for the instruction set this translation unit is compiled for
// (kernels_isa.cpp is compiled once per ISA with its own flags): AVX-512 (16 lanes), AVX2 +
// FMA (8), WebAssembly SIMD128 (4) or plain C++ (1). The kernels are written once against this
// type. exp and erf are polynomial approximations (about 1 ulp and 1.5e-7 absolute, the erf
// formula PyTorch's vectorized CPU GELU uses) so that every lane computes the same function.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__AVX512F__)
// GCC 12's AVX-512 intrinsics pass _mm512_undefined_*() as masked-off inputs, which its own
// -Wuninitialized then reports at every use (GCC PR 105593).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#if !defined(__clang__)  // clang has no -Wmaybe-uninitialized
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#pragma GCC diagnostic pop
#define TEACH_SIMD_AVX512 1
#elif defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define TEACH_SIMD_AVX2 1
#elif defined(__wasm_simd128__)
#include <wasm_simd128.h>
#define TEACH_SIMD_WASM 1
#endif

namespace teach::infer {
namespace {  // internal linkage: each ISA's object file has its own copy (no ODR clash)

#if TEACH_SIMD_AVX512
struct V {
  __m512 v;
  static constexpr int L = 16;
  static V zero() { return {_mm512_setzero_ps()}; }
  static V set(float x) { return {_mm512_set1_ps(x)}; }
  static V load(const float* p) { return {_mm512_loadu_ps(p)}; }
  void store(float* p) const { _mm512_storeu_ps(p, v); }
  friend V operator+(V a, V b) { return {_mm512_add_ps(a.v, b.v)}; }
  friend V operator-(V a, V b) { return {_mm512_sub_ps(a.v, b.v)}; }
  friend V operator*(V a, V b) { return {_mm512_mul_ps(a.v, b.v)}; }
  friend V operator/(V a, V b) { return {_mm512_div_ps(a.v, b.v)}; }
  friend V fma(V a, V b, V c) { return {_mm512_fmadd_ps(a.v, b.v, c.v)}; }
  friend V max(V a, V b) { return {_mm512_max_ps(a.v, b.v)}; }
  friend V min(V a, V b) { return {_mm512_min_ps(a.v, b.v)}; }
  friend V abs(V a) { return {_mm512_abs_ps(a.v)}; }
  friend V round_nearest(V a) { return {_mm512_roundscale_ps(a.v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)}; }
  // 2^n for integral n in float range.
  friend V pow2i(V n) {
    return {
        _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_add_epi32(_mm512_cvtps_epi32(n.v), _mm512_set1_epi32(127)), 23))};
  }
  friend V select_lt(V a, V b, V x, V y) {
    return {_mm512_mask_blend_ps(_mm512_cmp_ps_mask(a.v, b.v, _CMP_LT_OQ), y.v, x.v)};
  }
  friend V copysign(V mag, V sgn) {
    const __m512i m = _mm512_set1_epi32(0x80000000);
    return {_mm512_castsi512_ps(_mm512_or_si512(_mm512_andnot_si512(m, _mm512_castps_si512(mag.v)),
                                                _mm512_and_si512(m, _mm512_castps_si512(sgn.v))))};
  }
  friend float hsum(V a) { return _mm512_reduce_add_ps(a.v); }
  friend float hmax(V a) { return _mm512_reduce_max_ps(a.v); }
};
#elif TEACH_SIMD_AVX2
struct V {
  __m256 v;
  static constexpr int L = 8;
  static V zero() { return {_mm256_setzero_ps()}; }
  static V set(float x) { return {_mm256_set1_ps(x)}; }
  static V load(const float* p) { return {_mm256_loadu_ps(p)}; }
  void store(float* p) const { _mm256_storeu_ps(p, v); }
  friend V operator+(V a, V b) { return {_mm256_add_ps(a.v, b.v)}; }
  friend V operator-(V a, V b) { return {_mm256_sub_ps(a.v, b.v)}; }
  friend V operator*(V a, V b) { return {_mm256_mul_ps(a.v, b.v)}; }
  friend V operator/(V a, V b) { return {_mm256_div_ps(a.v, b.v)}; }
  friend V fma(V a, V b, V c) { return {_mm256_fmadd_ps(a.v, b.v, c.v)}; }
  friend V max(V a, V b) { return {_mm256_max_ps(a.v, b.v)}; }
  friend V min(V a, V b) { return {_mm256_min_ps(a.v, b.v)}; }
  friend V abs(V a) { return {_mm256_andnot_ps(_mm256_set1_ps(-0.0f), a.v)}; }
  friend V round_nearest(V a) { return {_mm256_round_ps(a.v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)}; }
  friend V pow2i(V n) {
    return {
        _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n.v), _mm256_set1_epi32(127)), 23))};
  }
  friend V select_lt(V a, V b, V x, V y) { return {_mm256_blendv_ps(y.v, x.v, _mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ))}; }
  friend V copysign(V mag, V sgn) {
    const __m256 m = _mm256_set1_ps(-0.0f);
    return {_mm256_or_ps(_mm256_andnot_ps(m, mag.v), _mm256_and_ps(m, sgn.v))};
  }
  friend float hsum(V a) {
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
  }
  friend float hmax(V a) {
    __m128 s = _mm_max_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
    s = _mm_max_ps(s, _mm_movehl_ps(s, s));
    s = _mm_max_ss(s, _mm_movehdup_ps(s));
    return _mm_cvtss_f32(s);
  }
};
#elif TEACH_SIMD_WASM
struct V {
  v128_t v;
  static constexpr int L = 4;
  static V zero() { return {wasm_f32x4_splat(0.0f)}; }
  static V set(float x) { return {wasm_f32x4_splat(x)}; }
  static V load(const float* p) { return {wasm_v128_load(p)}; }
  void store(float* p) const { wasm_v128_store(p, v); }
  friend V operator+(V a, V b) { return {wasm_f32x4_add(a.v, b.v)}; }
  friend V operator-(V a, V b) { return {wasm_f32x4_sub(a.v, b.v)}; }
  friend V operator*(V a, V b) { return {wasm_f32x4_mul(a.v, b.v)}; }
  friend V operator/(V a, V b) { return {wasm_f32x4_div(a.v, b.v)}; }
  friend V fma(V a, V b, V c) { return {wasm_f32x4_add(wasm_f32x4_mul(a.v, b.v), c.v)}; }
  friend V max(V a, V b) { return {wasm_f32x4_max(a.v, b.v)}; }
  friend V min(V a, V b) { return {wasm_f32x4_min(a.v, b.v)}; }
  friend V abs(V a) { return {wasm_f32x4_abs(a.v)}; }
  friend V round_nearest(V a) { return {wasm_f32x4_nearest(a.v)}; }
  friend V pow2i(V n) {
    return {wasm_i32x4_shl(wasm_i32x4_add(wasm_i32x4_trunc_sat_f32x4(n.v), wasm_i32x4_splat(127)), 23)};
  }
  friend V select_lt(V a, V b, V x, V y) { return {wasm_v128_bitselect(x.v, y.v, wasm_f32x4_lt(a.v, b.v))}; }
  friend V copysign(V mag, V sgn) {
    const v128_t m = wasm_i32x4_splat(int32_t(0x80000000));
    return {wasm_v128_or(wasm_v128_andnot(mag.v, m), wasm_v128_and(sgn.v, m))};
  }
  friend float hsum(V a) {
    return (wasm_f32x4_extract_lane(a.v, 0) + wasm_f32x4_extract_lane(a.v, 1)) +
           (wasm_f32x4_extract_lane(a.v, 2) + wasm_f32x4_extract_lane(a.v, 3));
  }
  friend float hmax(V a) {
    return std::fmax(std::fmax(wasm_f32x4_extract_lane(a.v, 0), wasm_f32x4_extract_lane(a.v, 1)),
                     std::fmax(wasm_f32x4_extract_lane(a.v, 2), wasm_f32x4_extract_lane(a.v, 3)));
  }
};
#else
struct V {
  float v;
  static constexpr int L = 1;
  static V zero() { return {0.0f}; }
  static V set(float x) { return {x}; }
  static V load(const float* p) { return {*p}; }
  void store(float* p) const { *p = v; }
  friend V operator+(V a, V b) { return {a.v + b.v}; }
  friend V operator-(V a, V b) { return {a.v - b.v}; }
  friend V operator*(V a, V b) { return {a.v * b.v}; }
  friend V operator/(V a, V b) { return {a.v / b.v}; }
  friend V fma(V a, V b, V c) { return {a.v * b.v + c.v}; }  // std::fma is a slow library call without hardware FMA
  friend V max(V a, V b) { return {a.v > b.v ? a.v : b.v}; }
  friend V min(V a, V b) { return {a.v < b.v ? a.v : b.v}; }
  friend V abs(V a) { return {std::fabs(a.v)}; }
  friend V round_nearest(V a) { return {std::nearbyint(a.v)}; }
  friend V pow2i(V n) {
    const int32_t bits = (int32_t(n.v) + 127) << 23;
    float f;
    std::memcpy(&f, &bits, 4);
    return {f};
  }
  friend V select_lt(V a, V b, V x, V y) { return a.v < b.v ? x : y; }
  friend V copysign(V mag, V sgn) { return {std::copysign(mag.v, sgn.v)}; }
  friend float hsum(V a) { return a.v; }
  friend float hmax(V a) { return a.v; }
};
#endif

// e^x: Cody-Waite range reduction and the degree-5 minimax polynomial of Cephes' expf; 0 below
// -87.3 (underflow), so masked scores contribute nothing.
inline V exp(V x) {
  const V lo = V::set(-87.3365447f), hi = V::set(88.3762626f);
  const V xc = min(max(x, lo), hi);
  const V n = round_nearest(xc * V::set(1.44269504088896341f));
  V r = fma(n, V::set(-0.693359375f), xc);
  r = fma(n, V::set(2.12194440e-4f), r);
  V p = V::set(1.9875691500e-4f);
  p = fma(p, r, V::set(1.3981999507e-3f));
  p = fma(p, r, V::set(8.3334519073e-3f));
  p = fma(p, r, V::set(4.1665795894e-2f));
  p = fma(p, r, V::set(1.6666665459e-1f));
  p = fma(p, r, V::set(5.0000001201e-1f));
  const V y = fma(p * r, r, r + V::set(1.0f));
  return select_lt(x, lo, V::zero(), y * pow2i(n));
}

// erf by Abramowitz & Stegun 7.1.26 (|error| <= 1.5e-7).
inline V erf(V x) {
  const V one = V::set(1.0f), ax = abs(x);
  const V t = one / fma(V::set(0.3275911f), ax, one);
  V p = V::set(1.061405429f);
  p = fma(p, t, V::set(-1.453152027f));
  p = fma(p, t, V::set(1.421413741f));
  p = fma(p, t, V::set(-0.284496736f));
  p = fma(p, t, V::set(0.254829592f));
  const V e = exp(V::zero() - ax * ax);
  return copysign(one - p * t * e, x);
}

}  // namespace
}  // namespace teach::infer
