// The safetensors reader and writer (teach/formats/safetensors.h): round trips, a file made by
// the reference Python writer layout, and every malformed file a one-line error.
#include "teach/formats/safetensors.h"

#include <gtest/gtest.h>

#include <cstring>

#include "teach/core/error.h"
#include "test_util.h"

using namespace teach;
using namespace teach::formats;

namespace {

std::string header_file(const std::string& json, size_t data_bytes) {
  std::string out(8, '\0');
  const uint64_t n = json.size();
  for (int i = 0; i < 8; ++i) out[size_t(i)] = char((n >> (8 * i)) & 0xff);
  return out + json + std::string(data_bytes, '\x01');
}

void expect_error(const std::string& bytes, const std::string& needle) {
  try {
    SafeTensors::parse(bytes, "f.safetensors");
    FAIL() << "no error for " << needle;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_NE(msg.find("f.safetensors"), std::string::npos) << msg;
  }
}

}  // namespace

TEST(SafeTensors, RoundTripKeepsTensorsAndMetadata) {
  const std::vector<float> a = {1, 2, 3, 4, 5, 6};
  const std::vector<double> b = {-1.5};
  const std::vector<int32_t> c = {7, 8, 9};
  const std::string bytes =
      serialize_safetensors({{"a", DType::f32, {2, 3}, {reinterpret_cast<const char*>(a.data()), 24}},
                             {"b", DType::f64, {}, {reinterpret_cast<const char*>(b.data()), 8}},
                             {"c.int", DType::i32, {3}, {reinterpret_cast<const char*>(c.data()), 12}},
                             {"empty", DType::f32, {0, 4}, {}}},
                            {{"format", "x"}, {"note", "héllo"}});
  EXPECT_EQ((bytes.size() - 8 - 24 - 8 - 12) % 8, 0u) << "header padded to 8 bytes";
  const auto st = SafeTensors::parse(bytes, "f.safetensors");
  EXPECT_EQ(st.metadata().at("note"), "héllo");
  EXPECT_EQ(st.tensors().size(), 4u);
  const float* pa = st.f32("a", {2, 3});
  EXPECT_EQ(std::vector<float>(pa, pa + 6), a);
  EXPECT_EQ(st.tensors().at("b").shape, std::vector<int64_t>{});
  EXPECT_EQ(*static_cast<const double*>(st.tensors().at("b").data), -1.5);
  EXPECT_EQ(st.tensors().at("c.int").dtype, DType::i32);
  EXPECT_EQ(st.tensors().at("empty").nbytes, 0u);
  // Through a file and mmap.
  test::TempDir dir;
  write_safetensors(dir / "t.safetensors", {{"a", DType::f32, {2, 3}, {reinterpret_cast<const char*>(a.data()), 24}}},
                    {});
  const auto fs = SafeTensors::open(dir / "t.safetensors");
  EXPECT_EQ(fs.f32("a", {2, 3})[5], 6.0f);
}

TEST(SafeTensors, ReadsTheReferenceLayout) {
  // As written by the Python package: tensors sorted by name, no padding, dtype strings.
  const std::string json =
      R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"y":{"dtype":"U8","shape":[3],"data_offsets":[8,11]}})";
  std::string bytes = header_file(json, 0);
  const float x[2] = {0.5f, -2.0f};
  bytes.append(reinterpret_cast<const char*>(x), 8);
  bytes += "abc";
  const auto st = SafeTensors::parse(bytes, "f.safetensors");
  EXPECT_EQ(st.f32("x", {2})[1], -2.0f);
  EXPECT_EQ(std::string(static_cast<const char*>(st.tensors().at("y").data), 3), "abc");
}

TEST(SafeTensors, MalformedFilesAreOneLineErrors) {
  const std::string ok = R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
  expect_error("abc", "truncated (3 bytes, no header)");
  expect_error(std::string("\xff\xff\xff\xff\xff\xff\xff\x7f", 8) + "{}", "exceeds 100 MiB");
  expect_error(header_file(ok, 0).substr(0, 20), "truncated (header of");
  expect_error(header_file("{not json", 0), "not valid JSON");
  expect_error(header_file("[1,2]", 0), "not a JSON object");
  expect_error(header_file(ok, 4), "outside the 4 data bytes");  // truncated data
  expect_error(header_file(ok, 12), "4 bytes after the last tensor");
  expect_error(header_file(R"({"x":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", 8),
               "F32 [3] needs 12 bytes, data_offsets give 8");
  expect_error(header_file(R"({"x":{"dtype":"F16","shape":[2],"data_offsets":[0,8]}})", 8), "F16 [2] needs 4 bytes");
  expect_error(header_file(R"({"x":{"dtype":"Q4","shape":[2],"data_offsets":[0,8]}})", 8), "unsupported dtype 'Q4'");
  expect_error(header_file(R"({"x":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", 8),
               "not a non-negative integer");
  expect_error(header_file(R"({"x":{"dtype":"F32","shape":[4294967296,4294967296,16],"data_offsets":[0,8]}})", 8),
               "larger than the file");
  expect_error(header_file(R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[8,0]}})", 8), "outside the 8 data bytes");
  expect_error(header_file(R"({"x":{"dtype":"F32","shape":[2]}})", 8),
               "expected exactly dtype, shape and data_offsets");
  expect_error(
      header_file(
          R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"y":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
          8),
      "overlaps");
  expect_error(header_file(R"({"x":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", 8), "has a hole at byte 0");
  expect_error(header_file(R"({"__metadata__":{"a":1}})", 0), "__metadata__.a is not a string");
}

TEST(SafeTensors, TypedAccessNamesTheProblem) {
  const float a[4] = {};
  const auto st = SafeTensors::parse(
      serialize_safetensors({{"w", DType::f32, {2, 2}, {reinterpret_cast<const char*>(a), 16}}}, {}), "m.safetensors");
  try {
    st.f32("w", {4});
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "safetensors file m.safetensors: tensor w has shape [2, 2], expected [4]");
  }
  try {
    st.f32("v", {4});
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "safetensors file m.safetensors: missing tensor v");
  }
}

TEST(SafeTensors, FuzzRegressions) {
  // Found by fuzz/fuzz_safetensors.cpp: a header "{}" followed by NUL bytes inside its stated
  // length was accepted (the JSON parser stopped at the NUL), and a file without tensors or
  // metadata was serialized with the header "null".
  const auto bytes =
      test::read_text(test::source_path("tests/fuzz_regressions/safetensors_header_nul_and_empty.safetensors"));
  expect_error(bytes, "the header is not valid JSON (it holds a NUL byte)");
  const auto empty = serialize_safetensors({}, {});
  EXPECT_EQ(empty.substr(8, 2), "{}");
  EXPECT_TRUE(SafeTensors::parse(empty, "f.safetensors").tensors().empty());
}
