// The USE Lite tokenizer: hand-checked segmentations on a tiny vocabulary (each case worked out
// by hand from the original's algorithm, including its quirks), normalization, bad input, and
// a few segmentations with the real vocabulary. Equality with the original on the real
// vocabulary over many sentences is in test_use_lite.cpp.
#include "teach/text/tokenizer.h"

#include <gtest/gtest.h>

#include <vector>

#include "teach/core/error.h"
#include "teach/text/use_lite.h"
#include "test_util.h"

namespace teach::text {
namespace {

using Ids = std::vector<int32_t>;

// Ids 0-5 are reserved (never matched); 6.. are the pieces.
UseTokenizer tiny() {
  return UseTokenizer({{"\xEF\xBF\xBD", 0},  // 0 unknown (U+FFFD, one UTF-16 unit)
                       {"<s>", 0},           // 1
                       {"</s>", 0},          // 2
                       {"x1", 0},            // 3
                       {"x2", 0},            // 4
                       {"x3", 0},            // 5
                       {"\xE2\x96\x81"
                        "a",
                        -1},       // 6 "▁a"
                       {"b", -2},  // 7
                       {"\xE2\x96\x81"
                        "ab",
                        -3},                      // 8 "▁ab"
                       {"c", -1},                 // 9
                       {"\xE2\x96\x81", -3},      // 10 "▁"
                       {"\xF0\x9F\x98\x80", -1},  // 11 U+1F600, two UTF-16 units
                       {"bc", 0},                 // 12 (a null score in vocab.json reads as 0)
                       {"cd", -0.5}});            // 13
}

TEST(Tokenizer, PreprocessAddsWordBoundaries) {
  EXPECT_EQ(UseTokenizer::preprocess(""), u"");
  EXPECT_EQ(UseTokenizer::preprocess("a b"), u"\u2581a\u2581b");
  EXPECT_EQ(UseTokenizer::preprocess(" a"), u"\u2581\u2581a");
  // Only the ASCII space becomes "▁"; tab and newline stay.
  EXPECT_EQ(UseTokenizer::preprocess("a\tb\n"), u"\u2581a\tb\n");
}

TEST(Tokenizer, PreprocessIsNfkc) {
  EXPECT_EQ(UseTokenizer::preprocess("\xEF\xBD\x86\xEF\xBD\x95\xEF\xBC\xA1"), u"\u2581fuA");  // fullwidth
  EXPECT_EQ(UseTokenizer::preprocess("\xEF\xAC\x81x"), u"\u2581fix");                         // ligature fi
  EXPECT_EQ(UseTokenizer::preprocess("e\xCC\x81"), u"\u2581\u00e9");                          // composed
  EXPECT_EQ(UseTokenizer::preprocess("\xC2\xBD"), u"\u25811\u20442");                         // ½ -> 1⁄2
  EXPECT_EQ(UseTokenizer::preprocess("a\xC2\xA0"
                                     "b"),
            u"\u2581a\u2581b");  // NBSP -> space
  // Outside the BMP: two UTF-16 units, as JavaScript strings hold it.
  EXPECT_EQ(UseTokenizer::preprocess("\xF0\x9F\x98\x80"), u"\u2581\xD83D\xDE00");
}

TEST(Tokenizer, ViterbiPicksTheBestSum) {
  auto t = tiny();
  // "▁abc": ▁a + bc = -1 + 0 beats ▁ab + c = -4 and ▁a + b + c = -4.
  EXPECT_EQ(t.encode("abc"), (Ids{6, 12}));
  // "▁abcd": ▁a + bc = -1 at 4 symbols, then "d" has no piece: unknown (score 0).
  EXPECT_EQ(t.encode("abcd"), (Ids{6, 12, 0}));
}

TEST(Tokenizer, TiesGoToTheLaterStart) {
  auto t = tiny();
  // "▁ab" (-3) ties with "▁a" + "b" (-1 - 2); candidates ending at 3 are visited by increasing
  // start and ">=" keeps the later one: ▁a, b.
  EXPECT_EQ(t.encode("ab"), (Ids{6, 7}));
}

TEST(Tokenizer, UnknownsMergeAndKeepWordBoundaries) {
  auto t = tiny();
  EXPECT_EQ(t.encode("a z"), (Ids{6, 10, 0}));   // ▁a ▁ <unk>
  EXPECT_EQ(t.encode("a zz"), (Ids{6, 10, 0}));  // two unknowns merge
  EXPECT_EQ(t.encode("zz"), (Ids{10, 0}));
  EXPECT_EQ(t.encode("z a"), (Ids{10, 0, 6}));
  EXPECT_EQ(t.encode("a  a"), (Ids{6, 10, 6}));
  EXPECT_EQ(t.encode(""), Ids{});
}

TEST(Tokenizer, SurrogatePairsAreTwoSymbols) {
  auto t = tiny();
  // "▁" + U+1F600: the piece 11 spans both units (-1 - 3 = -4), but the unknown low surrogate
  // (score 0 + best of the unreached middle, 0) wins the tie-break at the end; the backward
  // pass then reads id 0 at the unreached middle and merges it: ▁ <unk>.
  EXPECT_EQ(t.encode("\xF0\x9F\x98\x80"), (Ids{10, 0}));
  EXPECT_EQ(t.encode("a\xF0\x9F\x98\x80"), (Ids{6, 0}));
}

TEST(Tokenizer, RejectsInvalidUtf8InOneLine) {
  auto t = tiny();
  for (const char* bad : {"\xFF", "a\xC3", "\xE2\x82", "\xC0\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80"}) {
    try {
      t.encode(bad);
      FAIL() << "accepted invalid UTF-8";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("invalid UTF-8"), std::string::npos);
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  }
}

TEST(Tokenizer, VocabularyErrors) {
  EXPECT_THROW(UseTokenizer({{"a", 0}}), Error);  // not more than the reserved ids
  test::TempDir dir;
  test::write_text(dir / "v.json", "[[\"a\", 0], ");
  EXPECT_THROW(UseTokenizer::load(dir / "v.json"), Error);
  test::write_text(dir / "v.json", "[[\"a\", \"x\"]]");
  EXPECT_THROW(UseTokenizer::load(dir / "v.json"), Error);
  EXPECT_THROW(UseTokenizer::load(dir / "missing.json"), Error);
}

TEST(Tokenizer, NullScoreIsZeroAndZeroMeansUnset) {
  // vocab.json may hold null scores: they read as 0, and a running best of exactly 0 counts as
  // "none yet", so the next candidate replaces it. "▁a" (0) loses to "▁" + "a" (-2 - 1), and
  // with no "a" piece, to the unknown id (0 + 0) that ends at the same place.
  test::TempDir dir;
  test::write_text(dir / "v.json",
                   "[[\"u\",0],[\"s\",0],[\"e\",0],[\"1\",0],[\"2\",0],[\"3\",0],[\"\\u2581a\",null],"
                   "[\"a\",-1],[\"\\u2581\",-2]]");
  auto t = UseTokenizer::load(dir / "v.json");
  EXPECT_EQ(t.encode("a"), (Ids{8, 7}));
  EXPECT_EQ(t.encode("a a"), (Ids{8, 7, 6}));
  test::write_text(dir / "v.json", "[[\"u\",0],[\"s\",0],[\"e\",0],[\"1\",0],[\"2\",0],[\"3\",0],[\"\\u2581a\",null]]");
  auto u = UseTokenizer::load(dir / "v.json");
  EXPECT_EQ(u.encode("a"), (Ids{0}));
  EXPECT_EQ(u.encode("a a"), (Ids{0}));
}

// The real vocabulary (needs scripts/setup.sh): segmentations checked piece by piece.
TEST(Tokenizer, RealVocabulary) {
  const auto dir = UseLiteEncoder::default_model_dir();
  ASSERT_TRUE(std::filesystem::exists(dir / "vocab.json")) << dir << " is missing: run scripts/setup.sh";
  auto t = UseTokenizer::load(dir / "vocab.json");
  ASSERT_EQ(t.vocab_size(), 8000u);
  auto pieces = [&](const std::string& s) {
    std::vector<std::string> out;
    for (int32_t id : t.encode(s)) out.push_back(t.piece(id));
    return out;
  };
  using P = std::vector<std::string>;
  EXPECT_EQ(pieces("a person walks forward"), (P{"\u2581a", "\u2581person", "\u2581walk", "s", "\u2581forward"}));
  EXPECT_EQ(t.encode("a person walks forward"), (Ids{11, 362, 1374, 7, 1366}));
  EXPECT_EQ(pieces("sit down"), (P{"\u2581sit", "\u2581down"}));
  // ▁hell + o = -9.61 - 6.70 beats the ▁he / l / lo splits; "▁pose" exists but "pose" does not.
  EXPECT_EQ(pieces("hello world"), (P{"\u2581hell", "o", "\u2581world"}));
  EXPECT_EQ(pieces("T-pose"), (P{"\u2581T", "-", "pos", "e"}));
  EXPECT_EQ(pieces("HELLO"), (P{"\u2581H", "ELL", "O"}));  // case is kept
  // An out-of-vocabulary character: "▁" then one merged unknown for the surrogate pair.
  EXPECT_EQ(t.encode("\xF0\x9F\x98\x80"), (Ids{30, 0}));
  EXPECT_EQ(t.piece(30), "\u2581");
  EXPECT_EQ(t.encode(""), Ids{});
}

}  // namespace
}  // namespace teach::text
