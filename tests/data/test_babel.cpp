// BABEL parsing and TEACH pair extraction (DEFINITIONS §3): hand-computed cases, the
// fixture, malformed input, and the real val file against tests/ref/babel_pairs.py.
#include "babel_fixture.h"
#include "teach/data/babel.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "teach/core/error.h"
#include "test_util.h"

namespace teach::data {
namespace {

using fixtures::babel_fixture_json;
using fixtures::write_babel_fixture;

// A time whose int(t * 30) is exactly `frame` (a quarter frame in, safe from rounding).
double at(int64_t frame) { return (static_cast<double>(frame) + 0.25) / kBabelFps; }

struct Seg {
  std::string text;
  int64_t start, end;  // frames
};

BabelSequence sequence(const std::vector<Seg>& segs, const std::string& sid = "7") {
  BabelSequence seq;
  seq.sid = sid;
  seq.feat_p = "X/" + sid + "_poses.npz";
  std::vector<BabelLabel> labels;
  for (const Seg& s : segs) {
    BabelLabel l;
    l.proc_label = s.text;
    l.start_t = at(s.start);
    l.end_t = at(s.end);
    labels.push_back(l);
  }
  seq.frame_ann = labels;
  return seq;
}

BabelPair pair(std::string a_text, std::string b_text, FrameRange a, FrameRange t, FrameRange b, bool from_transition,
               const std::string& sid = "7") {
  return {sid, std::move(a_text), std::move(b_text), a, t, b, from_transition};
}

TEST(BabelFrames, TruncatesAndClampsAndSorts) {
  BabelSequence seq;
  seq.sid = "1";
  seq.feat_p = "f.npz";
  BabelLabel late, early;
  late.proc_label = "late";
  late.start_t = 4.1;  // 4.1 * 30 = 122.99999999999999 -> 122, as Python's int()
  late.end_t = 11.0;   // 330, clamped to the 300 frames of the sequence
  early.proc_label = "early";
  early.start_t = 0;
  early.end_t = 4.2;  // 126
  seq.frame_ann = std::vector<BabelLabel>{late, early};
  auto segs = frame_segments(seq, 300);
  ASSERT_EQ(segs.size(), 2u);
  EXPECT_EQ(segs[0].text, "early");
  EXPECT_EQ(segs[0].start, 0);
  EXPECT_EQ(segs[0].end, 126);
  EXPECT_EQ(segs[1].text, "late");
  EXPECT_EQ(segs[1].start, 122);
  EXPECT_EQ(segs[1].end, 300);
  seq.frame_ann.reset();
  EXPECT_TRUE(frame_segments(seq, 300).empty());
}

TEST(BabelPairs, OverlapSplitUsesTheReleasedFormula) {
  // over = a_e - b_s = 20, cut = int(100 + 10) = 110: A = [0, 110], B = [111, 200).
  auto pairs = sequence_pairs(sequence({{"walk", 0, 100}, {"run", 80, 200}}), 300);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], pair("walk", "run", {0, 111}, {111, 111}, {111, 200}, false));
  EXPECT_EQ(pairs[0].total(), (FrameRange{0, 200}));
  EXPECT_EQ(pairs[0].length_b_with_transition(), 89);

  // Odd overlap: cut = int(100 + 7.5) = 107.
  pairs = sequence_pairs(sequence({{"walk", 0, 100}, {"run", 85, 200}}), 300);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].a, (FrameRange{0, 108}));
  EXPECT_EQ(pairs[0].b, (FrameRange{108, 200}));

  // Deep overlap: cut = 100 + 25 = 125 passes b's end, B = [126, 110) has -16 frames.
  pairs = sequence_pairs(sequence({{"walk", 0, 100}, {"run", 50, 110}}), 300);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].b, (FrameRange{126, 110}));
  EXPECT_EQ(pairs[0].length_b_with_transition(), -16);
  EXPECT_FALSE(accepted(pairs[0], kEvalLimits));

  // Contained segments are neither before nor after: no pair.
  EXPECT_TRUE(sequence_pairs(sequence({{"walk", 0, 100}, {"wave", 20, 60}}), 300).empty());
}

TEST(BabelPairs, TransitionTriplet) {
  // a_e = 100 < b_s = 130: A = [0, 100], T = [101, 129], B = [130, 250).
  auto pairs = sequence_pairs(sequence({{"walk", 0, 100}, {"transition", 100, 130}, {"sit", 130, 250}}), 300);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], pair("walk", "sit", {0, 101}, {101, 130}, {130, 250}, true));
  EXPECT_EQ(pairs[0].length_b_with_transition(), 149);

  // Overlapping triplet: over = b_s - a_e = -9, cut = int(135 - 4.5) = 130, the overlap's middle.
  pairs = sequence_pairs(sequence({{"throw", 30, 135}, {"transition", 122, 150}, {"catch", 126, 240}}), 300);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], pair("throw", "catch", {30, 140}, {140, 140}, {140, 240}, false));  // cut = 135 + 4.5
  EXPECT_EQ(pairs[1], pair("throw", "catch", {30, 131}, {131, 131}, {131, 240}, true));

  // Two actions on each side: every before x after combination.
  pairs = sequence_pairs(
      sequence({{"a1", 0, 100}, {"a2", 10, 105}, {"transition", 100, 130}, {"b1", 125, 200}, {"b2", 128, 210}}), 300);
  int triplets = 0;
  for (const auto& p : pairs) triplets += p.from_transition;
  EXPECT_EQ(triplets, 4);

  // Transitions are never the plain neighbours of an action.
  EXPECT_TRUE(sequence_pairs(sequence({{"walk", 0, 100}, {"transition", 90, 200}}), 300).empty());
}

TEST(BabelPairs, PoseSegmentsAreDropped) {
  for (const char* pose : {"t-pose", "a-pose", "t pose", "a pose", "tpose", "apose"}) {
    auto seq = sequence({{pose, 0, 60}, {"walk", 50, 200}});
    EXPECT_TRUE(sequence_pairs(seq, 300).empty()) << pose;
    EXPECT_TRUE(is_pose_label(pose));
  }
  // Verbatim comparison: other spellings stay.
  auto pairs = sequence_pairs(sequence({{"tposes", 0, 60}, {"walk", 50, 200}}), 300);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].text_a, "tposes");
  // A dropped pose cannot bridge a triplet either.
  EXPECT_TRUE(sequence_pairs(sequence({{"tpose", 0, 100}, {"transition", 100, 130}, {"sit", 130, 250}}), 300).empty());
}

TEST(BabelPairs, LengthLimitsAreInclusive) {
  auto one = [](std::vector<Seg> segs) {
    auto pairs = sequence_pairs(sequence(segs), 2000);
    EXPECT_EQ(pairs.size(), 1u);
    return pairs.at(0);
  };
  // over = 0, cut = a_e: A = [a_s, a_e] has a_e - a_s + 1 frames.
  EXPECT_TRUE(accepted(one({{"x", 0, 14}, {"y", 14, 100}}), kTrainLimits));   // A: 15
  EXPECT_FALSE(accepted(one({{"x", 0, 13}, {"y", 13, 100}}), kTrainLimits));  // A: 14
  EXPECT_FALSE(accepted(one({{"x", 0, 13}, {"y", 13, 100}}), kEvalLimits));
  EXPECT_TRUE(accepted(one({{"x", 0, 100}, {"y", 100, 116}}), kTrainLimits));   // B: 15
  EXPECT_FALSE(accepted(one({{"x", 0, 100}, {"y", 100, 115}}), kTrainLimits));  // B: 14
  EXPECT_TRUE(accepted(one({{"x", 0, 749}, {"y", 749, 900}}), kTrainLimits));   // A: 750
  const BabelPair long_a = one({{"x", 0, 750}, {"y", 750, 900}});               // A: 751
  EXPECT_FALSE(accepted(long_a, kTrainLimits));
  EXPECT_TRUE(accepted(long_a, kEvalLimits));
  // The transition counts towards the second action: B 5 + T 9 = 14, then 6 + 9 = 15.
  EXPECT_FALSE(accepted(one({{"x", 0, 100}, {"transition", 100, 110}, {"y", 110, 115}}), kTrainLimits));
  EXPECT_TRUE(accepted(one({{"x", 0, 100}, {"transition", 100, 110}, {"y", 110, 116}}), kTrainLimits));
}

TEST(BabelPairs, DeduplicatedAndMergedRanges) {
  // (jump, wave) is found from both segments, kept once; pairs come in sorted order.
  auto pairs = sequence_pairs(sequence({{"run", 135, 360}, {"wave", 60, 150}, {"jump", 0, 90}}), 600);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].text_a, "jump");
  EXPECT_EQ(pairs[0].text_b, "wave");
  EXPECT_EQ(pairs[1].text_a, "wave");
  EXPECT_EQ(pairs[1].text_b, "run");
  // Two labels on one range are one segment carrying the later label (file order).
  pairs = sequence_pairs(sequence({{"jump", 0, 90}, {"wave", 60, 150}, {"greet", 60, 150}}), 600);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].text_b, "greet");
}

TEST(BabelPairs, SequenceLengthCallback) {
  BabelFile file = parse_babel(babel_fixture_json(), "fixture");
  // 1001 with 250 frames: "sit down" ends at 250, B = [210, 250).
  auto set = babel_pairs(file, [](const BabelSequence& s) -> std::optional<int64_t> {
    if (s.sid == "1001") return 250;
    return std::nullopt;
  });
  EXPECT_EQ(set.stats.sequences_length_from_dur, 3);
  ASSERT_FALSE(set.pairs.empty());
  EXPECT_EQ(set.pairs[0].sid, "1001");
  EXPECT_EQ(set.pairs[0].b, (FrameRange{210, 250}));
  try {
    babel_pairs(file, [](const BabelSequence&) -> std::optional<int64_t> { return -1; });
    FAIL() << "negative length accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("negative"), std::string::npos) << e.what();
  }
}

nlohmann::json fixture_stats() {
  return {{"sequences", 5},
          {"sequences_with_frame_labels", 4},
          {"sequences_length_from_dur", 4},
          {"segments", 13},
          {"segments_dropped_pose", 2},
          {"pairs_found", 7},
          {"pairs_from_transition", 2},
          {"pairs_eval", 6},
          {"pairs_train", 5}};
}

TEST(BabelFixture, LayoutAndPairs) {
  test::TempDir dir;
  const auto path = dir / "babel-fixture.json";
  write_babel_fixture(path);
  BabelFile file = load_babel(path);
  ASSERT_EQ(file.sequences.size(), 5u);
  EXPECT_EQ(file.sequences[0].sid, "1001");
  EXPECT_EQ(file.sequences[4].sid, "1005");
  const BabelSequence* s1004 = file.find("1004");
  ASSERT_NE(s1004, nullptr);
  EXPECT_FALSE(s1004->frame_ann);
  ASSERT_TRUE(s1004->seq_ann);
  EXPECT_TRUE((*s1004->seq_ann)[0].act_cat.empty());
  EXPECT_EQ((*s1004->seq_ann)[0].end_t, 3.5);
  EXPECT_EQ(file.find("9999"), nullptr);
  const BabelSequence& s1001 = *file.find("1001");
  EXPECT_EQ(s1001.dur, 10.0);
  EXPECT_EQ(s1001.feat_p, "Fixture/subject1001/1001_poses.npz");
  ASSERT_TRUE(s1001.frame_ann);
  EXPECT_EQ((*s1001.frame_ann)[3].raw_label, "sitting down");
  EXPECT_EQ((*s1001.frame_ann)[0].act_cat, std::vector<std::string>{"walk"});

  BabelPairSet set = babel_pairs(file);
  const std::vector<BabelPair> expected = {
      pair("walk", "sit down", {60, 181}, {181, 210}, {210, 300}, true, "1001"),
      // 1002: over 30 -> cut 105; over 15 -> cut 157; over 0 -> cut 360 (B: 11 frames).
      pair("jump", "wave", {0, 106}, {106, 106}, {106, 150}, false, "1002"),
      pair("wave", "run", {60, 158}, {158, 158}, {158, 360}, false, "1002"),
      pair("run", "kick", {135, 361}, {361, 361}, {361, 372}, false, "1002"),
      // 1003: over 15 -> cut 97, B has 1102 frames.
      pair("stand", "walk away", {0, 98}, {98, 98}, {98, 1200}, false, "1003"),
      pair("throw", "catch", {30, 140}, {140, 140}, {140, 240}, false, "1005"),
      pair("throw", "catch", {30, 131}, {131, 131}, {131, 240}, true, "1005"),
  };
  EXPECT_EQ(set.pairs, expected);
  EXPECT_EQ(stats_to_json(set.stats), fixture_stats());
  // The same text parsed in memory gives the same result.
  EXPECT_EQ(babel_pairs(parse_babel(babel_fixture_json(), "mem")).pairs, expected);
}

TEST(BabelFixture, PythonReferenceAgrees) {
  test::TempDir dir;
  const auto path = dir / "babel-fixture.json";
  write_babel_fixture(path);
  EXPECT_EQ(nlohmann::json::parse(test::run_python("tests/ref/babel_pairs.py", path.string())), fixture_stats());
}

// Every malformed input gives a one-line teach::Error naming the file and the problem.
void expect_bad(const std::string& text, const std::string& needle) {
  try {
    parse_babel(text, "/x/bad.json");
    ADD_FAILURE() << "accepted: " << text.substr(0, 200);
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_EQ(msg.rfind("babel: /x/bad.json: ", 0), 0u) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << "expected '" << needle << "' in: " << msg;
  }
}

// The fixture with one sequence edited.
std::string edited(const std::function<void(nlohmann::ordered_json&)>& edit) {
  auto j = nlohmann::ordered_json::parse(babel_fixture_json());
  edit(j);
  return j.dump();
}

TEST(BabelMalformed, Syntax) {
  const std::string good = babel_fixture_json();
  expect_bad(good.substr(0, good.size() / 2), "invalid JSON");
  expect_bad("", "invalid JSON");
  expect_bad(R"({"1": {"feat_p": "a.npz", "dur": NaN}})", "invalid JSON");
  expect_bad(R"({"1": {"feat_p": "a.npz", "dur": 1e400}})", "invalid JSON");
  expect_bad("[1, 2]", "the top level is not an object");
  expect_bad("\"text\"", "the top level is not an object");
  expect_bad(R"({"1": [1]})", "sequence 1: not an object");
}

TEST(BabelMalformed, Fields) {
  using J = nlohmann::ordered_json;
  expect_bad(edited([](J& j) { j["1002"]["frame_ann"]["labels"][3]["start_t"] = "12.0"; }),
             "sequence 1002: frame_ann.labels[3].start_t is not a number (got a string)");
  expect_bad(edited([](J& j) { j["1002"]["frame_ann"]["labels"][1]["start_t"] = -0.5; }),
             "sequence 1002: frame_ann.labels[1].start_t is -0.5, not a time >= 0");
  expect_bad(edited([](J& j) { j["1002"]["frame_ann"]["labels"][0]["end_t"] = nullptr; }),
             "frame_ann.labels[0].end_t is missing");
  expect_bad(edited([](J& j) { j["1002"]["frame_ann"]["labels"][2]["end_t"] = 1.5; }),
             "frame_ann.labels[2].end_t 1.5 is before start_t 4.5");
  expect_bad(edited([](J& j) { j["1003"].erase("feat_p"); }), "sequence 1003: feat_p is missing");
  expect_bad(edited([](J& j) { j["1003"]["feat_p"] = ""; }), "sequence 1003: feat_p is empty");
  expect_bad(edited([](J& j) { j["1003"]["dur"] = 1e9; }), "dur is 1000000000.0 s, more than 24 hours");
  expect_bad(edited([](J& j) { j["1003"]["dur"] = true; }), "dur is not a number (got true)");
  expect_bad(edited([](J& j) { j["1003"].erase("dur"); }), "dur is missing");
  expect_bad(edited([](J& j) { j["1001"]["frame_ann"]["labels"] = J::object(); }),
             "frame_ann.labels is not a list (got an object)");
  expect_bad(edited([](J& j) { j["1001"]["frame_ann"] = 3; }), "frame_ann is not an object (got 3)");
  expect_bad(edited([](J& j) {
               j["1001"]["seq_ann"]["labels"][0]["act_cat"] = J::array({"walk", 4});
             }),
             "seq_ann.labels[0].act_cat[1] is not a string (got 4)");
  expect_bad(edited([](J& j) { j["1001"]["frame_ann"]["labels"][2].erase("proc_label"); }),
             "frame_ann.labels[2].proc_label is missing");
  expect_bad(edited([](J& j) { j["1001"]["babel_sid"] = 1002; }), "sequence 1001: babel_sid 1002 differs from the key");
  expect_bad(edited([](J& j) {
               J labels = J::array();
               for (int i = 0; i < 1001; ++i) labels.push_back(j["1002"]["frame_ann"]["labels"][0]);
               j["1002"]["frame_ann"]["labels"] = labels;
             }),
             "frame_ann.labels has 1001 entries, more than 1000");
  // A control character in a key cannot break the message onto two lines.
  expect_bad(R"({"a\nb": 5})", "sequence a?b: not an object");
}

TEST(BabelMalformed, MissingFile) {
  test::TempDir dir;
  try {
    load_babel(dir / "absent.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("BABEL json " + (dir / "absent.json").string() + ": cannot open (No such file"),
              std::string::npos)
        << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(BabelVal, StatsMatchPythonReference) {
  const auto path = test::shared_path("data/babel/babel-teach_val.json");
  const nlohmann::json cpp = stats_to_json(babel_pairs(load_babel(path)).stats);
  const nlohmann::json py = nlohmann::json::parse(test::run_python("tests/ref/babel_pairs.py", path.string()));
  EXPECT_EQ(cpp, py) << "C++ " << cpp.dump() << "\nPython " << py.dump();
  EXPECT_EQ(cpp.at("sequences"), 2191);
  EXPECT_EQ(cpp.at("sequences_with_frame_labels"), 1340);
  // The paper reports about 5.7k validation pairs.
  EXPECT_NEAR(cpp.at("pairs_eval").get<double>(), 5700, 150);
}

}  // namespace
}  // namespace teach::data
