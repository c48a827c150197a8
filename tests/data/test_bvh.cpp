// BVH reader, forward kinematics and writer: the shared corpus, an independent numpy FK, a
// hand-computed example, writer round trips and malformed files.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "teach/core/error.h"
#include "teach/formats/bvh.h"
#include "test_util.h"

using namespace teach::formats;

namespace teach::data {
namespace {

namespace fs = std::filesystem;
using teach::test::TempDir;

std::string join(const std::vector<std::string>& lines, const std::string& eol = "\n") {
  std::string s;
  for (const auto& l : lines) s += l + eol;
  return s;
}

// Three joints; line numbers matter to the malformed-file tests (line k is tiny_lines()[k-1]).
std::vector<std::string> tiny_lines() {
  return {
      "HIERARCHY",                                                                 // 1
      "ROOT Hips",                                                                 // 2
      "{",                                                                         // 3
      "\tOFFSET 0 0 0",                                                            // 4
      "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",  // 5
      "\tJOINT Chest",                                                             // 6
      "\t{",                                                                       // 7
      "\t\tOFFSET 0 10 0",                                                         // 8
      "\t\tCHANNELS 3 Zrotation Xrotation Yrotation",                              // 9
      "\t\tJOINT Arm",                                                             // 10
      "\t\t{",                                                                     // 11
      "\t\t\tOFFSET 2 0 0",                                                        // 12
      "\t\t\tCHANNELS 2 Yposition Zrotation",                                      // 13
      "\t\t\tEnd Site",                                                            // 14
      "\t\t\t{",                                                                   // 15
      "\t\t\t\tOFFSET 3 0 0",                                                      // 16
      "\t\t\t}",                                                                   // 17
      "\t\t}",                                                                     // 18
      "\t\tEnd Site",                                                              // 19
      "\t\t{",                                                                     // 20
      "\t\t\tOFFSET 0 5 0",                                                        // 21
      "\t\t}",                                                                     // 22
      "\t}",                                                                       // 23
      "}",                                                                         // 24
      "MOTION",                                                                    // 25
      "Frames: 2",                                                                 // 26
      "Frame Time: 0.5",                                                           // 27
      "0 0 0 0 0 0 0 0 0 0 0",                                                     // 28
      "1 2 3 90 90 0 0 0 0 1 90",                                                  // 29
  };
}

void expect_vec(const Vec3& got, const Vec3& want, double tol, const std::string& what) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], tol) << what << " axis " << k;
}

void expect_bvh_error(const std::string& text, int line, const std::string& needle) {
  try {
    parse_bvh(text, "bad.bvh");
    ADD_FAILURE() << "no error; expected line " << line << ": " << needle;
  } catch (const teach::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.bvh:" + std::to_string(line) + ": "), std::string::npos) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// tiny_lines() with line `n` (1-based) replaced; an empty replacement deletes the line.
std::string tiny_with(int n, const std::string& replacement) {
  auto lines = tiny_lines();
  if (replacement.empty())
    lines.erase(lines.begin() + (n - 1));
  else
    lines[n - 1] = replacement;
  return join(lines);
}

// ---- the hand-computed example ----

TEST(Bvh, TinyFileStructure) {
  const Bvh b = parse_bvh(join(tiny_lines()), "tiny");
  ASSERT_EQ(b.joints.size(), 3u);
  EXPECT_EQ(b.joints[0].name, "Hips");
  EXPECT_EQ(b.joints[1].parent, 0);
  EXPECT_EQ(b.joints[2].parent, 1);
  EXPECT_EQ(b.joints[1].offset, (Vec3{0, 10, 0}));
  EXPECT_FALSE(b.joints[0].end_site.has_value());
  EXPECT_EQ(*b.joints[1].end_site, (Vec3{0, 5, 0}));
  EXPECT_EQ(*b.joints[2].end_site, (Vec3{3, 0, 0}));
  EXPECT_EQ(b.joints[2].channels, (std::vector<BvhChannel>{BvhChannel::Yposition, BvhChannel::Zrotation}));
  EXPECT_EQ(b.num_channels(), 11);
  EXPECT_EQ(b.frames, 2);
  EXPECT_EQ(b.frame_time, 0.5);
  EXPECT_EQ(b.frame(1)[3], 90);
  EXPECT_EQ(b.find_joint("Arm"), 2);
  EXPECT_EQ(b.find_joint("Leg"), -1);
  EXPECT_THROW(b.frame(2), teach::Error);
}

TEST(Bvh, TinyFileKnownAnswer) {
  const Bvh b = parse_bvh(join(tiny_lines()), "tiny");
  const BvhPose rest = bvh_global_positions(b, 0);
  expect_vec(rest.positions[0], {0, 0, 0}, 1e-12, "rest Hips");
  expect_vec(rest.positions[1], {0, 10, 0}, 1e-12, "rest Chest");
  expect_vec(rest.positions[2], {2, 10, 0}, 1e-12, "rest Arm");
  expect_vec(rest.end_sites[0], {0, 0, 0}, 1e-12, "Hips has no End Site");
  expect_vec(rest.end_sites[1], {0, 15, 0}, 1e-12, "rest Chest end");
  expect_vec(rest.end_sites[2], {5, 10, 0}, 1e-12, "rest Arm end");

  // Frame 1: root at (1,2,3) with Zrotation 90 then Xrotation 90, so R = Rz(90) Rx(90) maps
  // x->y, y->z, z->x. Arm slides +1 along Y and turns 90 about Z.
  const BvhPose p = bvh_global_positions(b, 1);
  const Mat3 g0 = p.rotations[0];
  const Mat3 want{{0, 0, 1, 1, 0, 0, 0, 1, 0}};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(g0.m[i], want.m[i], 1e-12) << i;
  expect_vec(p.positions[0], {1, 2, 3}, 1e-12, "Hips");
  expect_vec(p.positions[1], {1, 2, 13}, 1e-12, "Chest");
  expect_vec(p.end_sites[1], {1, 2, 18}, 1e-12, "Chest end");
  expect_vec(p.positions[2], {1, 4, 14}, 1e-12, "Arm");
  expect_vec(p.end_sites[2], {1, 4, 17}, 1e-12, "Arm end");

  const auto all = bvh_global_positions(b);
  ASSERT_EQ(all.size(), 2u);
  expect_vec(all[1].positions[2], {1, 4, 14}, 1e-12, "batched Arm");
}

TEST(Bvh, ExporterQuirksParseTheSame) {
  const Bvh want = parse_bvh(join(tiny_lines()), "tiny");
  auto lines = tiny_lines();
  lines.insert(lines.begin() + 27, "");                      // blank line among the frames
  lines.insert(lines.begin() + 25, "# exported by a tool");  // comment after MOTION
  lines.insert(lines.begin() + 6, "   ");                    // whitespace-only line
  lines.insert(lines.begin() + 2, "// a comment line");
  lines[6] = "\tJOINT Chest {";    // brace on the JOINT line
  lines.erase(lines.begin() + 8);  // ... so drop the old "{" line
  lines.push_back("");
  lines.push_back("");
  const std::string text = "\xEF\xBB\xBF" + join(lines, "\r\n");  // BOM + CRLF
  const Bvh got = parse_bvh(text, "quirky");
  ASSERT_EQ(got.joints.size(), want.joints.size());
  for (std::size_t j = 0; j < got.joints.size(); ++j) {
    EXPECT_EQ(got.joints[j].name, want.joints[j].name);
    EXPECT_EQ(got.joints[j].offset, want.joints[j].offset);
    EXPECT_EQ(got.joints[j].channels, want.joints[j].channels);
  }
  EXPECT_EQ(got.motion, want.motion);
  // Blanks of any kind between tokens, a '+' sign, exponents, lowercase channel names.
  auto spaced = tiny_lines();
  spaced[4] = "  CHANNELS\t6  xposition Yposition Zposition\tZrotation Xrotation Yrotation  ";
  spaced[28] = "+1\t2e0  3 90 90 0 0 0 0 1 90 \t";
  EXPECT_EQ(parse_bvh(join(spaced), "spaced").motion, want.motion);
}

TEST(Bvh, MultipleRootsZeroChannelJointsAndNoFrames) {
  const std::string text =
      "HIERARCHY\nROOT A\n{\n OFFSET 1 0 0\n CHANNELS 0\n JOINT B\n {\n  OFFSET 0 1 0\n"
      "  CHANNELS 3 Xposition Yposition Zposition\n }\n}\nROOT C\n{\n OFFSET 5 5 5\n"
      " CHANNELS 1 Yrotation\n End Site\n {\n  OFFSET 1 0 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n"
      "0.5 0 0 90\n";
  const Bvh b = parse_bvh(text, "multi");
  ASSERT_EQ(b.joints.size(), 3u);
  EXPECT_EQ(b.joints[2].parent, -1);
  const BvhPose p = bvh_global_positions(b, 0);
  expect_vec(p.positions[1], {1.5, 1, 0}, 1e-12, "B slides on X");
  expect_vec(p.end_sites[2], {5, 5, 4}, 1e-12, "C's End Site after Ry(90)");

  const Bvh empty = parse_bvh(
      "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
      "MOTION\nFrames: 0\nFrame Time: 0.033333\n",
      "empty");
  EXPECT_EQ(empty.frames, 0);
  EXPECT_TRUE(empty.motion.empty());
  EXPECT_TRUE(bvh_global_positions(empty).empty());
}

// ---- the shared corpus ----

struct LabelRow {
  std::string file, rig;
  double fps;
  int64_t frames;
};

std::vector<LabelRow> read_labels() {
  std::istringstream in(teach::test::read_text(teach::test::shared_path("data/mocap/labels.tsv")));
  std::string line;
  std::getline(in, line);
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::istringstream ss(s);
    for (std::string f; std::getline(ss, f, '\t');) out.push_back(f);
    return out;
  };
  const auto header = split(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  std::vector<LabelRow> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto f = split(line);
    rows.push_back({f.at(col.at("file")), f.at(col.at("rig")), std::stod(f.at(col.at("fps"))),
                    std::stoll(f.at(col.at("frames")))});
  }
  return rows;
}

TEST(BvhCorpus, EveryFileParsesWithTheLabelledCounts) {
  // Joints and channels per frame of each rig, from rigs.md.
  const std::map<std::string, std::pair<int, int>> rigs = {{"cmu_cgspeed", {31, 96}},
                                                           {"cmu_max", {31, 96}},
                                                           {"cmu_asf", {31, 96}},
                                                           {"cmu_daz", {43, 132}},
                                                           {"cmu_iclone_cc", {100, 303}},
                                                           {"boxing", {21, 66}},
                                                           {"deepmimic_humanoid3d", {15, 48}},
                                                           {"amp_humanoid", {15, 48}}};
  const auto rows = read_labels();
  ASSERT_EQ(rows.size(), 137u);
  std::size_t on_disk = 0;
  for (const auto& e : fs::recursive_directory_iterator(teach::test::shared_path("data/mocap/bvh")))
    on_disk += e.path().extension() == ".bvh";
  EXPECT_EQ(on_disk, rows.size());
  for (const auto& r : rows) {
    SCOPED_TRACE(r.file);
    const Bvh b = load_bvh(teach::test::shared_path("data/mocap/" + r.file));
    ASSERT_TRUE(rigs.count(r.rig)) << r.rig;
    EXPECT_EQ(int(b.joints.size()), rigs.at(r.rig).first);
    EXPECT_EQ(b.num_channels(), rigs.at(r.rig).second);
    EXPECT_EQ(b.frames, r.frames);
    EXPECT_NEAR(1.0 / b.frame_time, r.fps, 1e-5 * r.fps);
    EXPECT_EQ(b.joints[0].parent, -1);
    EXPECT_EQ(b.joints[0].channels.size(), 6u);
  }
}

// Reference positions of rigs.md (metres, all channels zero) against FK of the rest pose.
void expect_rest_pose(const std::string& file, double scale, const std::map<std::string, Vec3>& joints,
                      const std::map<std::string, Vec3>& end_sites) {
  Bvh b = load_bvh(teach::test::shared_path("data/mocap/bvh/" + file));
  std::fill(b.motion.begin(), b.motion.end(), 0.0);
  const BvhPose p = bvh_global_positions(b, 0);
  for (const auto& [name, want] : joints) {
    const int j = b.find_joint(name);
    ASSERT_GE(j, 0) << name;
    expect_vec(scale * p.positions[j], want, 6e-4, file + " " + name);
  }
  for (const auto& [name, want] : end_sites) {
    const int j = b.find_joint(name);
    ASSERT_GE(j, 0) << name;
    expect_vec(scale * p.end_sites[j], want, 6e-4, file + " End Site of " + name);
  }
}

TEST(BvhCorpus, RestPosesMatchRigsMd) {
  expect_rest_pose("assimp_boxing/Boxing_Toes.bvh", 0.01,
                   {{"LeftWrist", {0.690, 0.531, 0.000}},
                    {"RightKnee", {-0.120, -0.422, 0.000}},
                    {"LeftToes", {0.120, -0.922, 0.150}},
                    {"Head", {0.000, 0.641, 0.000}}},
                   {});
  expect_rest_pose("deepmimic/humanoid3d_walk.bvh", 1.0,
                   {{"left_ankle", {0.000, -0.831, -0.085}},
                    {"left_wrist", {-0.024, -0.054, -0.183}},
                    {"neck", {0.000, 0.460, 0.000}}},
                   {{"left_ankle", {0.134, -0.881, -0.085}}});
  expect_rest_pose("isaacgymenvs_amp/amp_humanoid_walk.bvh", 1.0,
                   {{"right_shin", {0.000, -0.085, -0.422}}, {"left_hand", {-0.024, 0.183, -0.054}}},
                   {{"right_foot", {0.134, -0.085, -0.881}}});
}

// bvh_fk.py's quaternion FK of one frame against ours.
void expect_matches_numpy(const std::string& rel, int64_t frame) {
  const fs::path path = teach::test::shared_path("data/mocap/bvh/" + rel);
  const Bvh b = load_bvh(path);
  const BvhPose p = bvh_global_positions(b, frame);
  std::istringstream out(teach::test::run_python("tests/ref/bvh_fk.py", path.string() + " " + std::to_string(frame)));
  int joints = 0, ends = 0;
  for (std::string line; std::getline(out, line);) {
    std::istringstream ls(line);
    std::string name;
    ls >> name;
    std::vector<double> v;
    for (double x; ls >> x;) v.push_back(x);
    const bool end = name.size() > 4 && name.substr(name.size() - 4) == "@end";
    const int j = b.find_joint(end ? name.substr(0, name.size() - 4) : name);
    ASSERT_GE(j, 0) << name;
    if (end) {
      ASSERT_EQ(v.size(), 3u);
      expect_vec(p.end_sites[j], {v[0], v[1], v[2]}, 1e-6, rel + " " + name);
      ++ends;
    } else {
      ASSERT_EQ(v.size(), 12u);
      expect_vec(p.positions[j], {v[0], v[1], v[2]}, 1e-6, rel + " " + name);
      for (int k = 0; k < 9; ++k) EXPECT_NEAR(p.rotations[j].m[k], v[3 + k], 1e-9) << rel << " " << name;
      ++joints;
    }
  }
  EXPECT_EQ(joints, int(b.joints.size())) << rel;
  int want_ends = 0;
  for (const auto& j : b.joints) want_ends += j.end_site.has_value();
  EXPECT_EQ(ends, want_ends) << rel;
}

TEST(BvhCorpus, ForwardKinematicsMatchesIndependentNumpy) {
  expect_matches_numpy("assimp_boxing/Boxing_Toes.bvh", 1234);    // Z X Y order, cm
  expect_matches_numpy("cmu_cgspeed_max/131_01.bvh", 500);        // mixed Z Y X / Z X Y orders
  expect_matches_numpy("deepmimic/humanoid3d_backflip.bvh", 15);  // angles beyond 180 degrees
  expect_matches_numpy("cmu_iclone_cc60/01_08.bvh", 700);         // 100 joints
}

// ---- writer ----

void expect_round_trip(const Bvh& a, const Bvh& b, double tol) {
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t j = 0; j < a.joints.size(); ++j) {
    EXPECT_EQ(a.joints[j].name, b.joints[j].name);
    EXPECT_EQ(a.joints[j].parent, b.joints[j].parent);
    EXPECT_EQ(a.joints[j].channels, b.joints[j].channels);
    expect_vec(b.joints[j].offset, a.joints[j].offset, tol, a.joints[j].name);
    ASSERT_EQ(a.joints[j].end_site.has_value(), b.joints[j].end_site.has_value());
    if (a.joints[j].end_site) expect_vec(*b.joints[j].end_site, *a.joints[j].end_site, tol, "end");
  }
  EXPECT_EQ(a.frame_time, b.frame_time);
  ASSERT_EQ(a.frames, b.frames);
  ASSERT_EQ(a.motion.size(), b.motion.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.motion.size(); ++i) worst = std::max(worst, std::abs(a.motion[i] - b.motion[i]));
  EXPECT_LE(worst, tol);
}

TEST(BvhWriter, TinyRoundTrip) {
  TempDir dir;
  Bvh b = parse_bvh(join(tiny_lines()), "tiny");
  b.motion[10] = 1.0 / 3.0;
  b.frame_time = 1.0 / 120.0;
  write_bvh(dir / "t.bvh", b);
  const Bvh r = load_bvh(dir / "t.bvh");
  expect_round_trip(b, r, 5e-7);
  // Writing what was read gives the same text again.
  EXPECT_EQ(format_bvh(r), teach::test::read_text(dir / "t.bvh"));
}

TEST(BvhWriter, CorpusFileRoundTrip) {
  TempDir dir;
  const Bvh b = load_bvh(teach::test::shared_path("data/mocap/bvh/cmu_cgspeed_daz/02_01.bvh"));
  write_bvh(dir / "daz.bvh", b);
  const Bvh r = load_bvh(dir / "daz.bvh");
  expect_round_trip(b, r, 1e-6);  // the file has 7-decimal values; we write 6
  const BvhPose pa = bvh_global_positions(b, 100), pb = bvh_global_positions(r, 100);
  for (std::size_t j = 0; j < pa.positions.size(); ++j) expect_vec(pb.positions[j], pa.positions[j], 1e-5, "fk");
}

TEST(BvhWriter, RefusesWhatCannotBeWrittenAndKeepsTheOldFile) {
  TempDir dir;
  const fs::path p = dir / "keep.bvh";
  const Bvh good = parse_bvh(join(tiny_lines()), "tiny");
  write_bvh(p, good);
  const std::string before = teach::test::read_text(p);
  auto expect_refused = [&](Bvh bad, const std::string& needle) {
    try {
      write_bvh(p, bad);
      ADD_FAILURE() << "no error; expected: " << needle;
    } catch (const teach::Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_EQ(teach::test::read_text(p), before);
  };
  Bvh bad = good;
  bad.motion[4] = std::nan("");
  expect_refused(bad, "non-finite motion value at index 4");
  bad = good;
  bad.joints[1].name = "Chest }";
  expect_refused(bad, "cannot be written");
  bad = good;
  bad.joints[2].name = "Chest";
  expect_refused(bad, "duplicate joint name 'Chest'");
  bad = good;
  bad.motion.pop_back();
  expect_refused(bad, "motion holds 21 values, expected 2 frames x 11 channels");
  bad = good;
  bad.frame_time = 0;
  expect_refused(bad, "Frame Time must be positive");
  bad = good;
  bad.joints[2].parent = 0;  // Arm under Hips after Chest's subtree started: fine (pre-order)
  EXPECT_NO_THROW(format_bvh(bad));
  bad.joints.push_back({"Late", 1, {}, {}, std::nullopt});  // a child of Chest after Arm left it
  expect_refused(bad, "breaks the depth-first order");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) files += e.path().filename() == "keep.bvh" ? 1 : 100;
  EXPECT_EQ(files, 1);
}

// ---- malformed files: each names the line and the problem ----

TEST(BvhMalformed, UnclosedJoint) {
  expect_bvh_error(tiny_with(24, ""), 24, "unbalanced braces: joint 'Hips' is not closed before MOTION");
}

TEST(BvhMalformed, ExtraClosingBrace) {
  auto lines = tiny_lines();
  lines.insert(lines.begin() + 24, "}");
  expect_bvh_error(join(lines), 25, "'}' without a matching '{'");
}

TEST(BvhMalformed, UnknownKeyword) { expect_bvh_error(tiny_with(8, "\t\tOFSET 0 10 0"), 8, "unknown keyword 'OFSET'"); }

TEST(BvhMalformed, RowWithTooFewValues) {
  expect_bvh_error(tiny_with(29, "1 2 3 90 90 0 0 0 0 1"), 29, "frame 1 has 10 values, expected 11");
}

TEST(BvhMalformed, RowWithTooManyValues) {
  expect_bvh_error(tiny_with(28, "0 0 0 0 0 0 0 0 0 0 0 0"), 28, "frame 0 has more than the 11 values");
}

TEST(BvhMalformed, NonNumericValue) {
  expect_bvh_error(tiny_with(29, "1 2 3 abc 90 0 0 0 0 1 90"), 29, "frame 1 value 3 'abc' is not a number");
}

TEST(BvhMalformed, NanAndHugeValues) {
  expect_bvh_error(tiny_with(28, "0 0 nan 0 0 0 0 0 0 0 0"), 28, "value 2 'nan' is not finite");
  expect_bvh_error(tiny_with(28, "0 0 0 1e999 0 0 0 0 0 0 0"), 28, "value 3 '1e999' is not finite");
  expect_bvh_error(tiny_with(28, "0 0 0 0 0 0 0 0 0 0 1.#QNAN"), 28, "is not a number");
}

TEST(BvhMalformed, FewerRowsThanFrames) {
  expect_bvh_error(tiny_with(26, "Frames: 3"), 26, "frame count mismatch: 'Frames: 3' but the file has 2 frame rows");
}

TEST(BvhMalformed, MoreRowsThanFrames) {
  expect_bvh_error(tiny_with(26, "Frames: 1"), 29, "more frame rows than 'Frames: 1'");
}

TEST(BvhMalformed, AbsurdFrameCountIsNotAllocated) {
  expect_bvh_error(tiny_with(26, "Frames: 1000000000000000"), 26, "frame count mismatch");
  expect_bvh_error(tiny_with(26, "Frames: 99999999999999999999999"), 26, "bad frame count");
  expect_bvh_error(tiny_with(26, "Frames: -1"), 26, "bad frame count '-1'");
}

TEST(BvhMalformed, ZeroOrNegativeFrameTime) {
  expect_bvh_error(tiny_with(27, "Frame Time: 0"), 27, "Frame Time must be positive");
  expect_bvh_error(tiny_with(27, "Frame Time: -0.0083"), 27, "Frame Time must be positive");
  expect_bvh_error(tiny_with(27, "Frame Time: fast"), 27, "bad Frame Time 'fast'");
}

TEST(BvhMalformed, MissingFrameTime) { expect_bvh_error(tiny_with(27, ""), 27, "expected 'Frame Time: ...'"); }

TEST(BvhMalformed, DuplicateJointName) {
  expect_bvh_error(tiny_with(10, "\t\tJOINT Chest"), 10, "duplicate joint name 'Chest'");
}

TEST(BvhMalformed, ChannelCountMismatch) {
  expect_bvh_error(tiny_with(13, "\t\t\tCHANNELS 3 Yposition Zrotation"), 13,
                   "CHANNELS declares 3 channels but lists 2");
  expect_bvh_error(tiny_with(13, "\t\t\tCHANNELS 7 Yposition Zrotation"), 13, "bad CHANNELS count '7'");
}

TEST(BvhMalformed, UnknownOrDuplicateChannel) {
  expect_bvh_error(tiny_with(9, "\t\tCHANNELS 3 Zrotation Wrotation Yrotation"), 9, "unknown channel 'Wrotation'");
  expect_bvh_error(tiny_with(13, "\t\t\tCHANNELS 2 Zrotation Zrotation"), 13, "duplicate channel 'Zrotation'");
}

TEST(BvhMalformed, BadOffset) {
  expect_bvh_error(tiny_with(8, "\t\tOFFSET 0 10"), 8, "OFFSET needs 3 numbers, got 2");
  expect_bvh_error(tiny_with(16, "\t\t\t\tOFFSET 3 x 0"), 16, "OFFSET value 'x' is not a number");
  expect_bvh_error(tiny_with(12, "\t\t\tOFFSET 2 inf 0"), 12, "OFFSET value 'inf' is not finite");
}

TEST(BvhMalformed, MissingSections) {
  auto lines = tiny_lines();
  lines.resize(24);
  expect_bvh_error(join(lines), 24, "missing MOTION section");
  expect_bvh_error(tiny_with(1, "HIERACHY"), 1, "expected HIERARCHY, got 'HIERACHY'");
  expect_bvh_error("", 1, "empty file");
  expect_bvh_error("\n\n  \n", 3, "empty file");
  expect_bvh_error("HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 1\n", 2, "no ROOT joint");
}

TEST(BvhMalformed, BrokenBlocks) {
  expect_bvh_error(tiny_with(14, "\t\t\tEnd Sight"), 14, "expected 'End Site'");
  expect_bvh_error(tiny_with(11, ""), 10, "expected '{' after JOINT Arm");
  expect_bvh_error(tiny_with(13, ""), 17, "joint 'Arm' has no CHANNELS");
  expect_bvh_error(tiny_with(13, "\t\t\tOFFSET 1 1 1"), 13, "second OFFSET in joint 'Arm'");
  expect_bvh_error(tiny_with(2, "ROOT"), 2, "ROOT without a name");
  expect_bvh_error(tiny_with(10, "\t\tROOT Arm"), 10, "ROOT inside joint 'Chest'");
  expect_bvh_error(tiny_with(5, ""), 5, "joint 'Hips' has a child before its CHANNELS");
}

TEST(BvhMalformed, AbsurdNesting) {
  std::string text = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  const int depth = 5000;
  for (int i = 1; i < depth; ++i) text += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nCHANNELS 0\n";
  for (int i = 0; i < depth; ++i) text += "}\n";
  text += "MOTION\nFrames: 0\nFrame Time: 1\n";
  try {
    parse_bvh(text, "deep.bvh");
    ADD_FAILURE();
  } catch (const teach::Error& e) {
    EXPECT_NE(std::string(e.what()).find("hierarchy nested too deeply"), std::string::npos) << e.what();
  }
}

TEST(BvhMalformed, MissingFileNamesThePath) {
  TempDir dir;
  try {
    load_bvh(dir / "absent.bvh");
    ADD_FAILURE();
  } catch (const teach::Error& e) {
    EXPECT_NE(std::string(e.what()).find("absent.bvh: cannot open (No such file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace teach::data
