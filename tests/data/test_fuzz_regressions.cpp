// Every input on which a fuzz target (fuzz/) crashed, run through the same parser: each must
// now be refused with a one-line teach::Error (or accepted), never crash or throw anything else.
// The inputs live in tests/fuzz_regressions/, named <target>_<what>.<ext>.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "teach/core/error.h"
#include "teach/data/npy.h"
#include "teach/formats/prompts.h"
#include "test_util.h"

using namespace teach::data;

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
  expect_one_line_error([&] { teach::generate::actions_from_args({bytes.substr(1)}); }, "text,seconds\\x0a");
  expect_one_line_error([&] { teach::generate::actions_from_args({"walk\nfast", "2\n x"}); }, "(\"walk\\x0afast\")");
}
