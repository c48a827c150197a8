// The text rule (core/text_rule.h): UTF-8 well formed, no Cc control but tab (a space), no
// bidirectional controls; the error names the first offending character.
#include <gtest/gtest.h>

#include "errors.h"
#include "teach/core/text_rule.h"

using namespace teach;

TEST(TextRule, KeepsTextAndTurnsTabsIntoSpaces) {
  EXPECT_EQ(checked_text("walk forward", "t"), "walk forward");
  EXPECT_EQ(checked_text("walk\tforward", "t"), "walk forward");
  EXPECT_EQ(checked_text("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80", "t"),
            "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80");
  EXPECT_EQ(checked_text("", "t"), "");
}

TEST(TextRule, RefusesControlsAndBrokenUtf8) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {std::string("a\0b", 3), "has the control character U+0000"},
      {"\x01\x02", "has the control character U+0001"},
      {"walk\n", "has the control character U+000A"},
      {"walk\r", "has the control character U+000D"},
      {"walk\x1b[31m", "has the control character U+001B"},
      {"del\x7f", "has the control character U+007F"},
      {"c1 \xc2\x85", "has the control character U+0085"},
      {"rtl \xe2\x80\xae", "has the control character U+202E"},
      {"isolate \xe2\x81\xa6", "has the control character U+2066"},
      {"walk\xff", "is not valid UTF-8 (at byte 5)"},
      {"\xc3", "is not valid UTF-8 (at byte 1)"},
      {"\xc0\xaf", "is not valid UTF-8 (at byte 1)"},          // overlong '/'
      {"\xed\xa0\x80", "is not valid UTF-8 (at byte 1)"},      // a surrogate
      {"\xf4\x90\x80\x80", "is not valid UTF-8 (at byte 1)"},  // past U+10FFFF
  };
  for (const auto& [text, message] : cases)
    test::expect_error_with([&] { checked_text(text, "action 3"); }, "action 3 " + message);
  // Nearby characters that are not controls pass.
  EXPECT_NO_THROW(checked_text("\xc2\xa0 \xe2\x80\xa9 \xe2\x81\xa5", "t"));  // U+00A0, U+2029, U+2065
}
