// The tfjs weights loader on small hand-made model folders: values across shard boundaries,
// and one-line errors for missing / mismatched tensors, truncated shards and bad JSON.
#include "teach/text/tfjs_weights.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstring>

#include "teach/core/error.h"
#include "test_util.h"

namespace teach::text {
namespace {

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

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  }
  ADD_FAILURE() << "no teach::Error";
  return "";
}

TEST(TextTfjsWeights, LoadsAcrossShards) {
  test::TempDir d;
  write_model(d);
  auto w = TfjsWeights::load(d / "model.json");
  EXPECT_EQ(w.size(), 3u);
  auto t = w.get("w", {2, 3}, at::kFloat);
  EXPECT_TRUE(torch::equal(t, torch::tensor({0.5f, 1.0f, 1.5f, 2.0f, 2.5f, 3.0f}).reshape({2, 3})));
  auto n = w.get("n", {2}, at::kInt);
  EXPECT_EQ(n[0].item<int>(), 7);
  EXPECT_EQ(n[1].item<int>(), -8);
  EXPECT_DOUBLE_EQ(w.scalar("s", at::kFloat), 0.125);
}

TEST(TextTfjsWeights, MissingTensor) {
  test::TempDir d;
  write_model(d);
  auto w = TfjsWeights::load(d / "model.json");
  EXPECT_NE(error_of([&] { w.get("nope", {1}, at::kFloat); }).find("missing tensor nope"), std::string::npos);
}

TEST(TextTfjsWeights, WrongShapeOrDtype) {
  test::TempDir d;
  write_model(d);
  auto w = TfjsWeights::load(d / "model.json");
  EXPECT_NE(error_of([&] { w.get("w", {3, 2}, at::kFloat); }).find("tensor w has shape [2, 3], expected [3, 2]"),
            std::string::npos);
  EXPECT_NE(error_of([&] { w.get("n", {2}, at::kFloat); }).find("tensor n has dtype int32, expected float32"),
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
  write_model(d, R"({"weightsManifest": [{"paths": [], "weights": [{"name": "x", "shape": [1], "dtype": "string"}]}]})");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("unsupported dtype string"),
            std::string::npos);
  write_model(d, R"({"weightsManifest": [{"paths": [], "weights": [{"name": "x", "shape": [1], "dtype": "float32",
      "quantization": {"dtype": "uint8", "min": 0, "scale": 1}}]}]})");
  EXPECT_NE(error_of([&] { TfjsWeights::load(d / "model.json"); }).find("quantized"), std::string::npos);
}

}  // namespace
}  // namespace teach::text
