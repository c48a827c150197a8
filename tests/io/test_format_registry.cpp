// The one format registry through the public API: the built-ins in order, names and suffixes,
// and a toy format a program registers (a CSV of the root's path), which save, motion_bytes,
// export_path, parse_formats and format_names then know without any other change.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <string>

#include "errors.h"
#include "motion_fixture.h"
#include "teach/teach.hpp"
#include "test_util.h"

namespace {

// One line per frame: the root's x,y,z.
std::string root_csv(const teach::Motion& m, const teach::ExportOptions&) {
  std::ostringstream out;
  out << "x,y,z\n";
  for (int64_t t = 0; t < m.frames; ++t) {
    const auto p = m.joint(t, 0);
    out << p[0] << ',' << p[1] << ',' << p[2] << '\n';
  }
  return out.str();
}

}  // namespace

TEST(FormatRegistry, BuiltinsInFormatsOrder) {
  const auto infos = teach::format_infos();
  ASSERT_GE(infos.size(), 7u);
  const char* names[] = {"npz", "amass", "bvh", "glb", "html", "mp4", "gif"};
  for (size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(infos[i].name, names[i]);
    EXPECT_EQ(teach::name_of(teach::Format(int(i))), names[i]);
  }
  EXPECT_FALSE(infos[5].in_memory);  // videos are files only
  EXPECT_TRUE(infos[3].in_memory);
  EXPECT_EQ(teach::format_of_path("a/b/walk_amass.npz"), "amass");  // the longest suffix wins
  EXPECT_EQ(teach::format_of_path("WALK.GLB"), "glb");
  EXPECT_EQ(teach::export_path("out/walk", "amass"), "out/walk_amass.npz");
  EXPECT_EQ(teach::parse_formats({"glb,npz", "npz"}), (std::vector<std::string>{"npz", "glb"}));
  teach::test::expect_error_with([] { teach::parse_formats({"npz,fbx"}); }, "unknown output format 'fbx'");
  teach::test::expect_error_with([] { teach::format_of_path("walk.fbx"); }, "cannot tell the format");
}

TEST(FormatRegistry, AToyFormatReachesEveryFunction) {
  teach::register_format({"csv", ".csv", "text/csv", true, false}, root_csv);
  const teach::Motion m = teach::fixtures::fixture_motion(12);
  const auto names = teach::format_names();
  EXPECT_EQ(names.back(), "csv");
  EXPECT_EQ(teach::export_path("walk", "csv"), "walk.csv");
  EXPECT_EQ(teach::format_of_path("x/walk.CSV"), "csv");
  EXPECT_EQ(teach::parse_formats({"csv,glb"}), (std::vector<std::string>{"glb", "csv"}));
  const auto bytes = teach::motion_bytes(m, "csv");
  EXPECT_EQ(std::count(bytes.begin(), bytes.end(), '\n'), 13);
  const teach::test::TempDir dir;
  teach::save(m, dir / "by_suffix.csv");
  teach::save(m, dir / "by_name.txt", "csv");
  EXPECT_EQ(teach::test::read_text(dir / "by_suffix.csv"), bytes);
  EXPECT_EQ(teach::test::read_text(dir / "by_name.txt"), bytes);
  // The motion is validated before any writer sees it.
  teach::Motion bad = m;
  bad.joints.pop_back();
  teach::test::expect_error_with([&] { teach::save(bad, dir / "bad.csv"); }, "joints");
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.csv"));
  // Names and suffixes are taken once.
  teach::test::expect_error_with(
      [] {
        teach::register_format({"csv", ".tsv", "text/csv"}, root_csv);
      },
      "is taken by format 'csv'");
  teach::test::expect_error_with(
      [] {
        teach::register_format({"glb2", ".glb", "x"}, root_csv);
      },
      "is taken by format 'glb'");
}
