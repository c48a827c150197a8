// teach/formats/web_weights.h: float16 and float24 conversions, and the web weights' round trips
// (the shipped model and USE-Lite packed and unpacked in each precision, against the originals).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "teach/core/error.h"
#include "teach/formats/model_file.h"
#include "teach/formats/safetensors.h"
#include "teach/formats/web_weights.h"
#include "teach/teach.hpp"
#include "teach/text/tfjs_weights.h"
#include "teach/text/use_lite.h"
#include "test_util.h"

namespace teach::formats {
namespace {

TEST(WebWeights, HalfConversionRoundsToNearestEven) {
  EXPECT_EQ(float_to_half(0.0f), 0x0000);
  EXPECT_EQ(float_to_half(-0.0f), 0x8000);
  EXPECT_EQ(float_to_half(1.0f), 0x3c00);
  EXPECT_EQ(float_to_half(-2.0f), 0xc000);
  EXPECT_EQ(float_to_half(65504.0f), 0x7bff);
  EXPECT_EQ(float_to_half(65520.0f), 0x7c00);  // the halfway point to 65536 rounds to even: inf
  EXPECT_EQ(float_to_half(std::numeric_limits<float>::infinity()), 0x7c00);
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(std::numeric_limits<float>::quiet_NaN()))));
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -24)), 0x0001);         // the smallest subnormal
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -25)), 0x0000);         // half of it: ties to even (0)
  EXPECT_EQ(float_to_half(std::ldexp(3.0f, -25)), 0x0002);         // 1.5 units: ties to even (2)
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3c00);  // halfway: even mantissa
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(3.0f, -11)), 0x3c02);
  // Every half reads back to itself.
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if ((h & 0x7c00) == 0x7c00 && (h & 0x3ff)) continue;  // nan payloads
    ASSERT_EQ(float_to_half(half_to_float(uint16_t(h))), h) << h;
  }
  // And a float lands within half a unit of the last place.
  for (float x : {0.1f, -3.14159f, 1e-3f, 123.456f, 7e-6f})
    EXPECT_LE(std::abs(half_to_float(float_to_half(x)) - x), std::abs(x) * std::ldexp(1.0f, -11) + 3e-8f) << x;
}

TEST(WebWeights, Float24KeepsFifteenMantissaBits) {
  for (float x : {0.1f, -3.14159f, 1e-30f, 123.456f, 1.0f, -0.0f}) {
    const float y = f24_to_float(float_to_f24(x));
    EXPECT_LE(std::abs(y - x), std::abs(x) * std::ldexp(1.0f, -16)) << x;
    EXPECT_EQ(float_to_f24(y), float_to_f24(x));
  }
  EXPECT_EQ(float_to_f24(1.0f), 0x3f8000u);  // float32 0x3f800000 without its low byte
  uint32_t bits = 0x3f800080u;               // 1 + 2^-16 exactly halfway: ties to even (down)
  float f;
  std::memcpy(&f, &bits, 4);
  EXPECT_EQ(f24_to_float(float_to_f24(f)), 1.0f);
  EXPECT_TRUE(std::isinf(f24_to_float(float_to_f24(std::numeric_limits<float>::infinity()))));
  EXPECT_TRUE(std::isnan(f24_to_float(float_to_f24(std::numeric_limits<float>::quiet_NaN()))));
}

TEST(WebWeights, PrecisionNames) {
  EXPECT_EQ(parse_precision("compact"), WebPrecision::compact);
  EXPECT_STREQ(to_string(parse_precision("f16")), "f16");
  EXPECT_THROW(parse_precision("f8"), Error);
}

TEST(WebWeights, ModelRoundTrips) {
  const auto path = default_model_path();
  const auto orig = formats::SafeTensors::open(path);
  for (WebPrecision p : {WebPrecision::f32, WebPrecision::compact, WebPrecision::f16}) {
    const std::string packed = pack_model(path, p);
    const std::string bytes = unpack_model(packed, "packed");
    const auto back = formats::SafeTensors::parse(bytes, "unpacked");
    EXPECT_EQ(back.metadata(), orig.metadata());
    size_t kept = 0;
    for (const auto& [name, t] : orig.tensors()) {
      if (name.rfind("motionencoder.", 0) == 0) {
        EXPECT_FALSE(back.contains(name)) << name;
        continue;
      }
      ++kept;
      ASSERT_TRUE(back.contains(name)) << name;
      const auto& u = back.tensors().at(name);
      ASSERT_EQ(u.dtype, formats::DType::f32);
      ASSERT_EQ(u.shape, t.shape);
      const float* a = static_cast<const float*>(t.data);
      const float* b = static_cast<const float*>(u.data);
      for (int64_t i = 0; i < t.numel(); ++i)
        ASSERT_LE(std::abs(a[i] - b[i]), p == WebPrecision::f16 ? std::abs(a[i]) * 4.9e-4f + 6e-8f : 0.0f) << name;
    }
    EXPECT_EQ(back.tensors().size(), kept);
  }
}

TEST(WebWeights, UseLiteRoundTrips) {
  const auto dir = text::UseLiteEncoder::default_model_dir();
  ASSERT_TRUE(std::filesystem::exists(dir / "model.json")) << dir << " is missing: run scripts/setup.sh";
  const auto orig = text::TfjsWeights::load(dir / "model.json");
  const test::TempDir tmp;
  for (WebPrecision p : {WebPrecision::f32, WebPrecision::compact, WebPrecision::f16}) {
    const auto packed = pack_tfjs(dir / "model.json", p);
    const auto back = unpack_tfjs(packed.model_json, packed.weights, "packed");
    test::write_text(tmp / "model.json", back.model_json);
    test::write_text(tmp / "weights.f32.bin", back.weights);
    const auto w = text::TfjsWeights::load(tmp / "model.json");
    ASSERT_EQ(w.names(), orig.names());
    const float* e0 = orig.f32("module/Embeddings_en", {8002, 256});
    const float* e1 = w.f32("module/Embeddings_en", {8002, 256});
    double worst = 0;
    for (int64_t i = 0; i < 8002 * 256; ++i) worst = std::max(worst, double(std::abs(e0[i] - e1[i])));
    if (p == WebPrecision::f32) {
      EXPECT_EQ(worst, 0.0);
    } else {
      EXPECT_GT(worst, 0.0);
    }
    if (p == WebPrecision::compact) {
      EXPECT_LT(worst, 1e-4);  // half a step of a row's 65535
    }
    const std::string ffn =
        "module_apply_default/Encoder_en/KonaTransformer/Encode/TransformerStack/Layer_1/"
        "TransformerLayer/FFN/conv1/Tensordot/Reshape_1";
    const float* f0 = orig.f32(ffn, {512, 1536});
    const float* f1 = w.f32(ffn, {512, 1536});
    for (int64_t i = 0; i < 512 * 1536; ++i)
      ASSERT_LE(std::abs(f0[i] - f1[i]), std::abs(f0[i]) * (p == WebPrecision::f16 ? 4.9e-4f : 1.53e-5f) + 6e-8f);
  }
  // A truncated or overlong weights.bin is refused in one line.
  const auto packed = pack_tfjs(dir / "model.json", WebPrecision::compact);
  EXPECT_THROW(unpack_tfjs(packed.model_json, std::string_view(packed.weights).substr(0, 1000), "x"), Error);
  EXPECT_THROW(unpack_tfjs(packed.model_json, packed.weights + "x", "x"), Error);
}

}  // namespace
}  // namespace teach::formats
