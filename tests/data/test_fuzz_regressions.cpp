// Every input on which a fuzz target (fuzz/) crashed, run through the same parser: each must
// now be refused with a one-line teach::Error (or accepted), never crash or throw anything else.
// The inputs live in tests/fuzz_regressions/, named <target>_<what>.<ext>.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "teach/core/error.h"
#include "teach/data/dataset.h"
#include "teach/formats/npy.h"
#include "teach/formats/tfjs_manifest.h"
#include "teach/teach.hpp"
#include "teach_train/train/checkpoint_header.h"
#include "test_util.h"

using namespace teach::data;
using namespace teach::formats;

namespace {

std::string input(const std::string& name) {
  std::ifstream f(teach::test::source_path("tests/fuzz_regressions/" + name), std::ios::binary);
  EXPECT_TRUE(f) << name;
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Runs `f`, which must throw a teach::Error whose message is one line and holds `needle`.
template <typename F>
void expect_one_line_error(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "accepted, expected an error with: " << needle;
  } catch (const teach::Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find_first_of("\n\r"), std::string::npos) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
  }
}

}  // namespace

// fuzz_npy: a header key with a newline in it was echoed raw into the error (two lines).
TEST(FuzzRegressions, NpyHeaderKeyWithANewlineIsEscaped) {
  const std::string bytes = input("npy_header_key_with_newline.npy");
  const std::span<const uint8_t> s(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  expect_one_line_error([&] { read_npy(s, "crash.npy"); }, "unexpected header key 'fortran_or");
  expect_one_line_error([&] { read_npy(s, "crash.npy"); }, "\\x0a\\x02");
}

// fuzz_npy: '|S0' (zero-width strings) made every element zero bytes, so the size check
// against the file passed for any shape; to_strings() then threw std::length_error (shape
// 111111111102201215 x 6) or ran out of memory (1 x 10^20). numpy never writes width 0.
TEST(FuzzRegressions, NpyZeroWidthStringsAreRefused) {
  for (const char* name : {"npy_zero_width_bytes_huge_shape.npy", "npy_zero_width_bytes_oom.npy"}) {
    const std::string bytes = input(name);
    const std::span<const uint8_t> s(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    expect_one_line_error([&] { read_npy(s, name); }, "zero-width strings are not supported");
  }
}

// fuzz_prompts (on its own CSV seed, taken as command-line arguments): an argument with a
// newline was echoed raw into "'...' has no duration" (two lines).
TEST(FuzzRegressions, PromptArgumentsWithNewlinesAreEscaped) {
  const std::string bytes = input("prompts_args_with_newline.bin");
  expect_one_line_error([&] { teach::actions_from_args({bytes.substr(1)}); }, "text,seconds\\x0a");
  expect_one_line_error([&] { teach::actions_from_args({"walk\nfast", "2\n x"}); }, "(\"walk\\x0afast\")");
}

// tfjs_manifest (review, confirmed by running fuzz_tfjs_manifest on these inputs): the element
// count of a shape was multiplied without a check (signed overflow: 2^62 x 4), and two tensors
// of 2^62 float32 wrapped the byte count to 0, which the shard size check then accepted.
TEST(FuzzRegressions, TfjsManifestSizesCannotOverflow) {
  using namespace teach::text;
  for (const char* name : {"tfjs_manifest_shape_overflow.json", "tfjs_manifest_bytes_wrap.json"}) {
    const auto j = parse_tfjs_model_json(input(name), name);
    size_t need = 0;
    expect_one_line_error([&] { tfjs_group_tensors(j["weightsManifest"][0], name, name, need); }, "too large");
  }
  // The largest real shapes still pass.
  const auto ok = parse_tfjs_model_json(
      R"({"weightsManifest": [{"paths": [], "weights": [{"name": "w", "shape": [8002, 512], "dtype": "float32"}]}]})",
      "ok");
  size_t need = 0;
  EXPECT_EQ(tfjs_group_tensors(ok["weightsManifest"][0], "ok", "ok", need).size(), 1u);
  EXPECT_EQ(need, 8002u * 512u * 4u);
}

namespace {

// The NUL-separated records of a fuzz_checkpoint_header input.
std::vector<std::string> records(const std::string& bytes) {
  std::vector<std::string> f(1);
  for (char c : bytes) {
    if (c == 0)
      f.emplace_back();
    else
      f.back() += c;
  }
  return f;
}

}  // namespace

// checkpoint_header (review, confirmed by running fuzz_checkpoint_header on these inputs):
// the config / model_config / meta records were parsed with nlohmann::json::parse unguarded
// (a json::parse_error, not a teach::Error, escaped; the CLI printed nlohmann's text), a
// non-object "model" in a train config threw json::type_error, and a "kind" with a newline
// was echoed raw.
TEST(FuzzRegressions, CheckpointHeaderRecordsAreRefusedInOneLine) {
  using namespace teach::train;
  auto r = records(input("checkpoint_header_config_not_json.bin"));
  expect_one_line_error([&] { checkpoint_config(r[3], "c.pt"); }, "checkpoint c.pt: its config is not valid JSON");
  r = records(input("checkpoint_header_model_not_object.bin"));
  expect_one_line_error([&] { checkpoint_config(r[3], "c.pt"); }, "'model' must be a JSON object");
  r = records(input("checkpoint_header_kind_with_newline.bin"));
  expect_one_line_error([&] { model_file_config(r[3], "m.pt"); }, "got \"te\\x0aach\"");
  r = records(input("checkpoint_header_meta_not_json.bin"));
  EXPECT_EQ(model_file_config(r[3], "m.pt").method, teach::Method::teach);
  expect_one_line_error([&] { model_file_meta(r[4], "m.pt"); }, "model m.pt: its meta record is not valid JSON");
}

// dataset (review): meta keys of the wrong type ("version": "1", "format": 7) threw
// json::type_error from meta.value() instead of the one-line refusal.
TEST(FuzzRegressions, DatasetMetaKeysOfTheWrongTypeAreRefused) {
  using namespace teach::data;
  NpyMap m;
  auto meta = [&](const std::string& text) {
    m["meta"] = NpyArray::from_unicode({}, std::vector<std::string>{text});
    m["meta"].name = "meta";
  };
  meta(R"({"format": 7})");
  expect_one_line_error([&] { parse_dataset(m, "d.npz"); }, "not a teach dataset (format '')");
  meta(R"({"format": "teach-dataset", "version": "1"})");
  expect_one_line_error([&] { parse_dataset(m, "d.npz"); }, "version -1 is not supported");
  meta(R"({"format": "teach-dataset", "version": 1, "checksum": 5})");
  expect_one_line_error([&] { parse_dataset(m, "d.npz"); }, "checksum mismatch");
}
