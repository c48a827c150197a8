// The tfjs weights loader on small hand-made model folders: values across shard boundaries,
// and one-line errors for missing / mismatched tensors, truncated shards and bad JSON.
#include "teach/text/tfjs_weights.h"

#include <gtest/gtest.h>
#include <cstring>
#include <functional>
#include <optional>
#include <vector>

#include "errors.h"
#include "teach/core/error.h"
#include "test_util.h"

namespace teach::text {
namespace {

using teach::test::error_of;

std::string bytes_of(const std::vector<float>& f, const std::vector<int32_t>& i) {
  std::string out(f.size() * 4 + i.size() * 4, '\0');
  std::memcpy(out.data(), f.data(), f.size() * 4);
  std::memcpy(out.data() + f.size() * 4, i.data(), i.size() * 4);
  return out;
}

const char* kManifest = R"({"modelTopology": {}, "weightsManifest": [{
  "paths": ["group1-shard1of2", "group1-shard2of2"],
  "weights": [{"name": "w", "shape": [2, 3], "dtype": "float32"},
              {"name": "n", "shape": [2], "dtype": "int32"},
              {"name": "s", "shape": [], "dtype": "float32"}]}]})";

// w = 0.5 .. 3.0, n = {7, -8}, s = 0.125; split at byte 10 (inside w).
void write_model(const test::TempDir& d, const std::string& manifest = kManifest, size_t cut_tail = 0) {
  std::string all = bytes_of({0.5f, 1.0f, 1.5f, 2.0f, 2.5f, 3.0f}, {7, -8});
  const float s = 0.125f;
  all.append(reinterpret_cast<const char*>(&s), 4);
  all = all.substr(0, all.size() - cut_tail);
  test::write_text(d / "model.json", manifest);
  test::write_text(d / "group1-shard1of2", all.substr(0, 10));
  test::write_text(d / "group1-shard2of2", all.substr(10));
}

TEST(TextTfjsWeights, LoadsAcrossShards) {
  test::TempDir d;
  write_model(d);
  auto w = TfjsWeights::load(d / "model.json");
  EXPECT_EQ(w.size(), 3u);
  EXPECT_EQ(w.names(), (std::vector<std::string>{"n", "s", "w"}));
  EXPECT_TRUE(w.contains("w"));
  EXPECT_FALSE(w.contains("nope"));
  EXPECT_EQ(w.path(), d / "model.json");
  // w straddles the two shards (the cut is at byte 10, inside its third value).
  const float* t = w.f32("w", {2, 3});
  EXPECT_EQ(std::vector<float>(t, t + 6), (std::vector<float>{0.5f, 1.0f, 1.5f, 2.0f, 2.5f, 3.0f}));
  const int32_t* n = w.i32("n", {2});
  EXPECT_EQ(n[0], 7);
  EXPECT_EQ(n[1], -8);
  EXPECT_DOUBLE_EQ(w.scalar("s", TfjsDType::float32), 0.125);
  // A copy shares the mapped shards: pointers stay valid after the original is gone.
  std::optional<TfjsWeights> original = TfjsWeights::load(d / "model.json");
  const TfjsWeights copy = *original;
  const float* kept = original->f32("w", {2, 3});
  original.reset();
  EXPECT_EQ(kept[5], 3.0f);
  EXPECT_EQ(copy.f32("w", {2, 3}), kept);
}

TEST(TextTfjsWeights, IntScalar) {
  test::TempDir d;
  write_model(d, R"({"weightsManifest": [{"paths": ["group1-shard1of2", "group1-shard2of2"],
      "weights": [{"name": "a", "shape": [8], "dtype": "float32"}, {"name": "k", "shape": [], "dtype": "int32"}]}]})");
  auto w = TfjsWeights::load(d / "model.json");
  // The same 36 bytes read as a [8] float32 and an int32 scalar: k holds the bits of 0.125f.
  EXPECT_EQ(w.f32("a", {8})[5], 3.0f);
  EXPECT_DOUBLE_EQ(w.scalar("k", TfjsDType::int32), double(0x3E000000));
  EXPECT_NE(error_of([&] { w.scalar("k", TfjsDType::float32); }).find("tensor k has dtype int32, expected float32"),
            std::string::npos);
  EXPECT_NE(error_of([&] { w.scalar("a", TfjsDType::float32); }).find("tensor a has shape [8], expected []"),
            std::string::npos);
}

TEST(TextTfjsWeights, MissingTensor) {
  test::TempDir d;
  write_model(d);
  auto w = TfjsWeights::load(d / "model.json");
  const auto m = error_of([&] { w.f32("nope", {1}); });
  EXPECT_NE(m.find("missing tensor nope"), std::string::npos) << m;
  EXPECT_NE(m.find((d / "model.json").string()), std::string::npos) << m;  // names the file
  EXPECT_NE(error_of([&] { w.i32("nope", {1}); }).find("missing tensor nope"), std::string::npos);
  EXPECT_NE(error_of([&] { w.scalar("nope", TfjsDType::int32); }).find("missing tensor nope"), std::string::npos);
}

TEST(TextTfjsWeights, WrongShapeOrDtype) {
  test::TempDir d;
  write_model(d);
  auto w = TfjsWeights::load(d / "model.json");
  EXPECT_NE(error_of([&] {
              w.f32("w", {3, 2});
            }).find("tensor w has shape [2, 3], expected [3, 2]"),
            std::string::npos);
  EXPECT_NE(error_of([&] { w.f32("w", {6}); }).find("tensor w has shape [2, 3], expected [6]"), std::string::npos);
  EXPECT_NE(error_of([&] { w.f32("n", {2}); }).find("tensor n has dtype int32, expected float32"), std::string::npos);
  EXPECT_NE(error_of([&] {
              w.i32("w", {2, 3});
            }).find("tensor w has dtype float32, expected int32"),
            std::string::npos);
}

TEST(TextTfjsWeights, TruncatedShard) {
  test::TempDir d;
  write_model(d, kManifest, 3);
  const auto m = error_of([&] { TfjsWeights::load(d / "model.json"); });
  EXPECT_NE(m.find("truncated"), std::string::npos) << m;
  EXPECT_NE(m.find("hold 33 bytes, the manifest needs 36"), std::string::npos) << m;
}

TEST(TextTfjsWeights, OversizedShard) {
  test::TempDir d;
  write_model(d);
  test::write_text(d / "group1-shard2of2", test::read_text(d / "group1-shard2of2") + "xxxx");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("more than the 36"), std::string::npos);
}

TEST(TextTfjsWeights, MissingShard) {
  test::TempDir d;
  write_model(d);
  std::filesystem::remove(d / "group1-shard2of2");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("group1-shard2of2: cannot open"),
            std::string::npos);
}

TEST(TextTfjsWeights, BadJson) {
  test::TempDir d;
  write_model(d, "{\"weightsManifest\": [");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("invalid JSON"), std::string::npos);
  write_model(d, "{\"modelTopology\": {}}");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("weightsManifest"), std::string::npos);
  write_model(d, R"({"weightsManifest": [{"paths": ["group1-shard1of2"], "weights": [{"name": "x"}]}]})");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("needs \"name\", \"shape\" and \"dtype\""),
            std::string::npos);
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "absent.json"); }).find("cannot open"), std::string::npos);
}

TEST(TextTfjsWeights, UnsupportedDtypeAndQuantization) {
  test::TempDir d;
  write_model(d,
              R"({"weightsManifest": [{"paths": [], "weights": [{"name": "x", "shape": [1], "dtype": "string"}]}]})");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("unsupported dtype string"), std::string::npos);
  write_model(d, R"({"weightsManifest": [{"paths": [], "weights": [{"name": "x", "shape": [1], "dtype": "float32",
      "quantization": {"dtype": "uint8", "min": 0, "scale": 1}}]}]})");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("quantized"), std::string::npos);
}

TEST(TextTfjsWeights, MalformedGroupsAndTensors) {
  test::TempDir d;
  auto load_error = [&](const std::string& manifest) {
    write_model(d, manifest);
    return error_of([&] { TfjsWeights::load(d / "model.json"); });
  };
  EXPECT_NE(load_error(R"({"weightsManifest": [{"weights": []}]})")
                .find("weightsManifest[0] needs \"paths\" and \"weights\""),
            std::string::npos);
  EXPECT_NE(load_error(R"({"weightsManifest": [{"paths": [3], "weights": []}]})").find("a path is not a string"),
            std::string::npos);
  EXPECT_NE(
      load_error(
          R"({"weightsManifest": [{"paths": [], "weights": [{"name": "x", "shape": [-1], "dtype": "float32"}]}]})")
          .find("tensor x has an invalid shape"),
      std::string::npos);
  EXPECT_NE(
      load_error(
          R"({"weightsManifest": [{"paths": [], "weights": [{"name": "x", "shape": [1.5], "dtype": "float32"}]}]})")
          .find("tensor x has an invalid shape"),
      std::string::npos);
  EXPECT_NE(
      load_error(
          R"({"weightsManifest": [{"paths": [], "weights": [{"name": "x", "shape": [100000, 100000, 100000], "dtype": "float32"}]}]})")
          .find("too large"),
      std::string::npos);
  // The same name twice (in two groups that each hold their bytes).
  EXPECT_NE(load_error(R"({"weightsManifest": [
      {"paths": ["group1-shard1of2", "group1-shard2of2"], "weights": [{"name": "x", "shape": [9], "dtype": "float32"}]},
      {"paths": ["group1-shard1of2", "group1-shard2of2"], "weights": [{"name": "x", "shape": [9], "dtype": "int32"}]}]})")
                .find("tensor x is listed twice"),
            std::string::npos);
  // A group with no tensors and no shards is fine.
  write_model(d, R"({"weightsManifest": [{"paths": [], "weights": []}]})");
  EXPECT_EQ(TfjsWeights::load(d / "model.json").size(), 0u);
}

}  // namespace
}  // namespace teach::text
