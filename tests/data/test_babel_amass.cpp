// Sequence lengths of BABEL sequences from an AMASS root (teach::data::amass_sequence_length,
// what `teach babel-pairs --amass DIR` uses).
#include <gtest/gtest.h>

#include <filesystem>

#include "babel_fixture.h"
#include "teach/core/error.h"
#include "teach/data/amass.h"
#include "teach/data/babel.h"
#include "test_util.h"

using namespace teach;
using namespace teach::data;
using teach::fixtures::babel_fixture_json;
using teach::fixtures::write_babel_fixture;

namespace {

void write_clip(const std::filesystem::path& path, int64_t frames, double fps) {
  std::filesystem::create_directories(path.parent_path());
  AmassClip c;
  c.frames = frames;
  c.pose_dim = kBodyPoseDim;
  c.poses.assign(size_t(frames * kBodyPoseDim), 0.0);
  c.trans.assign(size_t(frames * 3), 0.0);
  c.fps = fps;
  c.gender = "neutral";
  write_amass_fixture(path, c);
}

const BabelSequence& seq(const BabelFile& f, const std::string& sid) {
  const BabelSequence* s = f.find(sid);
  if (!s) throw std::runtime_error("fixture has no sequence " + sid);
  return *s;
}

template <class F>
void expect_error(F&& f, const std::string& substr) {
  try {
    f();
    ADD_FAILURE() << "no teach::Error; expected one containing '" << substr << "'";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(substr), std::string::npos) << "message: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "not one line: " << msg;
  }
}

}  // namespace

TEST(BabelAmassLength, LengthsFromTheClipsChangeThePairs) {
  test::TempDir dir;
  write_babel_fixture(dir / "babel.json");
  const BabelFile file = load_babel(dir / "babel.json");
  // 1001 (feat_p Fixture/subject1001/1001_poses.npz): 500 frames at 60 fps -> 250 at 30.
  write_clip(dir / "amass/Fixture/subject1001/1001_poses.npz", 500, 60);
  // 1003 in a layout without the leading dataset folder: 2400 frames at 120 fps -> 600.
  write_clip(dir / "amass/subject1003/1003_poses.npz", 2400, 120);
  const auto fn = amass_sequence_length(dir / "amass");
  EXPECT_EQ(fn(seq(file, "1001")), std::optional<int64_t>(250));
  EXPECT_EQ(fn(seq(file, "1003")), std::optional<int64_t>(600));
  EXPECT_EQ(fn(seq(file, "1002")), std::nullopt);  // no clip: length from dur
  EXPECT_EQ(fn(seq(file, "1005")), std::nullopt);

  const auto from_dur = babel_pairs(file).stats;
  const auto from_amass = babel_pairs(file, fn).stats;
  EXPECT_EQ(from_dur.sequences_length_from_dur, 4);
  EXPECT_EQ(from_amass.sequences_length_from_dur, 2);
  EXPECT_EQ(from_amass.sequences_with_frame_labels, 4);
  // The same as giving those lengths by hand.
  const auto by_hand = babel_pairs(file, [](const BabelSequence& s) -> std::optional<int64_t> {
                         if (s.sid == "1001") return 250;
                         if (s.sid == "1003") return 600;
                         return std::nullopt;
                       }).stats;
  EXPECT_EQ(stats_to_json(from_amass), stats_to_json(by_hand));
  // 1003's walk-away action is 1102 frames with dur's 1200 (over the training limit of
  // 750), about 500 with the clip's 600: one more training pair.
  EXPECT_EQ(from_amass.pairs_train, from_dur.pairs_train + 1);
  EXPECT_EQ(from_amass.pairs_found, from_dur.pairs_found);
}

TEST(BabelAmassLength, UnreadableClipsAreErrors) {
  test::TempDir dir;
  const BabelFile file = parse_babel(babel_fixture_json(), "fixture");
  const auto fn = amass_sequence_length(dir.path());
  // A file that is there but is no npz.
  std::filesystem::create_directories(dir / "Fixture/subject1001");
  test::write_text(dir / "Fixture/subject1001/1001_poses.npz", "not a zip");
  EXPECT_THROW(fn(seq(file, "1001")), Error);
  // A clip slower than 30 fps cannot be resampled the released way.
  write_clip(dir / "Fixture/subject1002/1002_poses.npz", 100, 20);
  expect_error([&] { fn(seq(file, "1002")); },
               "1002_poses.npz (BABEL sequence 1002): resample_indices: cannot upsample");
  // Under 0.5 s.
  write_clip(dir / "Fixture/subject1003/1003_poses.npz", 10, 60);
  expect_error([&] { fn(seq(file, "1003")); }, "clip too short");
  BabelSequence abs = seq(file, "1005");
  abs.feat_p = "/etc/passwd";
  expect_error([&] { fn(abs); }, "must be relative to the AMASS root");
}
