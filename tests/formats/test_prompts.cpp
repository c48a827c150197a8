// The prompt readers (teach/formats/prompts.h): TEXT SECONDS arguments, FlowMDM json, CSV and
// "text # seconds" lines, and the one-line errors for what they refuse.
#include <gtest/gtest.h>

#include "teach/core/error.h"
#include "teach/teach.hpp"
#include "test_util.h"

using namespace teach;

TEST(Prompts, ArgumentsAndFiles) {
  auto a = teach::actions_from_args({"walk forward", "2.5", "sit down", "2"});
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].text, "walk forward");
  EXPECT_EQ(a[0].frames, 75);
  EXPECT_EQ(a[1].frames, 60);
  EXPECT_THROW(teach::actions_from_args({"walk forward"}), Error);
  EXPECT_THROW(teach::actions_from_args({"walk", "two"}), Error);
  EXPECT_THROW(teach::actions_from_args({"walk", "-1"}), Error);
  EXPECT_THROW(teach::actions_from_args({"walk", "nan"}), Error);
  EXPECT_THROW(teach::actions_from_args({"walk", "99999"}), Error);
  test::TempDir dir;
  test::write_text(dir / "a.json", R"({"text": ["walk forward", "wave the right hand"], "lengths": [60, 45]})");
  auto j = teach::actions_from_file(dir / "a.json");
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[1].text, "wave the right hand");
  EXPECT_EQ(j[1].frames, 45);
  test::write_text(dir / "a.csv", "text,seconds\n\"walk, then stop\",2\nsit down,1.5\n");
  auto c = teach::actions_from_file(dir / "a.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].text, "walk, then stop");
  EXPECT_EQ(c[1].frames, 45);
  test::write_text(dir / "a.txt", "# my sequence\nwalk forward # 2\n\nturn around # 1.5\n");
  auto t = teach::actions_from_file(dir / "a.txt");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].text, "turn around");
  for (const auto& [name, text] :
       std::vector<std::pair<std::string, std::string>>{{"b.json", R"({"text": ["a"], "lengths": [1, 2]})"},
                                                        {"c.json", R"({"text": ["a"], "lengths": [1.5]})"},
                                                        {"d.json", "{not json"},
                                                        {"e.csv", "walk forward\n"},
                                                        {"f.txt", "walk forward\n"},
                                                        {"g.txt", "# only a comment\n"}}) {
    test::write_text(dir / name, text);
    EXPECT_THROW(teach::actions_from_file(dir / name), Error) << name;
  }
  EXPECT_THROW(teach::actions_from_file(dir / "missing.json"), Error);
}
