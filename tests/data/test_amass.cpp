// AMASS clips: fixture round trip, numpy-written clips, validation, 30 fps resampling.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "teach/core/error.h"
#include "teach/data/amass.h"
#include "teach/formats/npy.h"
#include "test_util.h"

using namespace teach::formats;

namespace teach::data {
namespace {

namespace fs = std::filesystem;
using teach::test::TempDir;

const char* kNpzCheck = "tests/ref/npz_check.py";

AmassClip make_clip(int64_t frames, int pose_dim, double fps) {
  AmassClip c;
  c.frames = frames;
  c.pose_dim = pose_dim;
  c.fps = fps;
  for (int64_t i = 0; i < frames * pose_dim; ++i) c.poses.push_back(std::sin(0.01 * double(i)));
  for (int64_t f = 0; f < frames; ++f) c.trans.insert(c.trans.end(), {0.01 * f, -0.5, 0.9 + 0.001 * f});
  for (int k = 0; k < 16; ++k) c.betas.push_back(0.1 * k - 0.8);
  c.gender = "female";
  return c;
}

// The arrays of a valid clip as an AMASS npz would hold them, to be broken by each test.
NpyMap clip_arrays(int64_t frames = 10) {
  const AmassClip c = make_clip(frames, 156, 120);
  const double fps[] = {c.fps};
  const std::string gender[] = {c.gender};
  NpyMap m;
  m["poses"] = NpyArray::from_f8({frames, 156}, c.poses);
  m["trans"] = NpyArray::from_f8({frames, 3}, c.trans);
  m["mocap_framerate"] = NpyArray::from_f8({}, fps);
  m["betas"] = NpyArray::from_f8({16}, c.betas);
  m["gender"] = NpyArray::from_unicode({}, gender);
  return m;
}

void expect_amass_error(const NpyMap& m, const std::string& needle) {
  TempDir dir;
  const fs::path p = dir / "clip.npz";
  write_npz(p, m, false);
  try {
    load_amass(p);
    ADD_FAILURE() << "no error; expected one mentioning: " << needle;
  } catch (const teach::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// numpy's answer for each (frames, fps) case, resampling to 30 fps.
std::vector<std::vector<int64_t>> numpy_indices(const std::vector<std::pair<int64_t, double>>& cases) {
  std::ostringstream args;
  args.precision(17);
  args << "linspace 30";
  for (const auto& [n, fps] : cases) args << " " << n << ":" << fps;
  std::istringstream out(teach::test::run_python(kNpzCheck, args.str()));
  std::vector<std::vector<int64_t>> all;
  for (std::string line; std::getline(out, line);) {
    std::istringstream row(line);
    all.emplace_back();
    for (int64_t v; row >> v;) all.back().push_back(v);
  }
  return all;
}

TEST(Amass, FixtureRoundTrip) {
  TempDir dir;
  const AmassClip c = make_clip(25, 156, 120);
  write_amass_fixture(dir / "c.npz", c);
  const AmassClip r = load_amass(dir / "c.npz");
  EXPECT_EQ(r.frames, 25);
  EXPECT_EQ(r.pose_dim, 156);
  EXPECT_EQ(r.poses, c.poses);
  EXPECT_EQ(r.trans, c.trans);
  EXPECT_EQ(r.fps, 120);
  EXPECT_EQ(r.betas, c.betas);
  EXPECT_EQ(r.gender, "female");
}

TEST(Amass, FixtureHasTheAmassLayout) {
  TempDir dir;
  AmassClip c = make_clip(4, 66, 60);  // body joints only: padded to SMPL-H's 156
  c.betas.resize(10);
  write_amass_fixture(dir / "c.npz", c);
  std::istringstream dump(teach::test::run_python(kNpzCheck, "dump " + (dir / "c.npz").string()));
  std::map<std::string, std::string> layout;  // name -> "descr;shape"
  for (std::string line; std::getline(dump, line);) {
    const auto a = line.find(';'), b = line.find(';', a + 1), d = line.find(';', b + 1);
    layout[line.substr(0, a)] = line.substr(a + 1, d - a - 1);
  }
  EXPECT_EQ(layout["poses"], "<f8;4x156");
  EXPECT_EQ(layout["trans"], "<f8;4x3");
  EXPECT_EQ(layout["mocap_framerate"], "<f8;-");
  EXPECT_EQ(layout["betas"], "<f8;16");
  EXPECT_EQ(layout["gender"], "<U7;-");
  EXPECT_EQ(layout["dmpls"], "<f8;4x8");
  const AmassClip r = load_amass(dir / "c.npz");
  EXPECT_EQ(r.pose_dim, 156);
  for (int64_t f = 0; f < 4; ++f) {
    for (int k = 0; k < 66; ++k) EXPECT_EQ(r.poses[f * 156 + k], c.poses[f * 66 + k]);
    for (int k = 66; k < 156; ++k) EXPECT_EQ(r.poses[f * 156 + k], 0.0);
  }
  EXPECT_EQ(r.betas[9], c.betas[9]);
  EXPECT_EQ(r.betas[15], 0.0);
}

TEST(Amass, ReadsANumpyWrittenClip) {
  TempDir dir;
  const fs::path p = dir / "np.npz";
  teach::test::run_python(kNpzCheck, "amass " + p.string() + " 90 120");
  const AmassClip c = load_amass(p);
  EXPECT_EQ(c.frames, 90);
  EXPECT_EQ(c.pose_dim, 156);
  EXPECT_EQ(c.fps, 120);
  EXPECT_EQ(c.gender, "male");
  ASSERT_EQ(c.betas.size(), 16u);
  EXPECT_DOUBLE_EQ(c.betas[0], -1.0);
  EXPECT_DOUBLE_EQ(c.poses[156 * 2 + 5], double((156 * 2 + 5) % 17) * 0.01 - 0.08);
  EXPECT_DOUBLE_EQ(c.trans[3 * 89 + 1], -0.02 * 89);
}

TEST(Amass, OtherSpellingsAndGenderEncodings) {
  TempDir dir;
  NpyMap m = clip_arrays();
  const double fps[] = {59.94};
  m.erase("mocap_framerate");
  m["mocap_frame_rate"] = NpyArray::from_f8({1}, fps);  // SMPL-X spelling, a 1-element array
  const std::string gender[] = {"neutral"};
  m["gender"] = NpyArray::from_bytes({1}, gender);                                 // bytes, as in some AMASS subsets
  m["poses"] = NpyArray::from_f4({10, 165}, std::vector<float>(10 * 165, 0.25f));  // SMPL-X, float32
  write_npz(dir / "x.npz", m, true);
  const AmassClip c = load_amass(dir / "x.npz");
  EXPECT_EQ(c.fps, 59.94);
  EXPECT_EQ(c.gender, "neutral");
  EXPECT_EQ(c.pose_dim, 165);
  EXPECT_EQ(c.poses[7], 0.25);
}

TEST(Amass, MislabelledFrameRatesAreCorrected) {
  TempDir dir;
  fs::create_directories(dir / "BMLhandball" / "S01");
  write_amass_fixture(dir / "BMLhandball" / "S01" / "a.npz", make_clip(200, 156, 50));
  EXPECT_EQ(load_amass(dir / "BMLhandball" / "S01" / "a.npz").fps, 240);
  write_amass_fixture(dir / "20160930_50032_poses.npz", make_clip(200, 156, 120));
  EXPECT_EQ(load_amass(dir / "20160930_50032_poses.npz").fps, 59);
}

// ---- validation ----

TEST(AmassMalformed, MissingPoses) {
  NpyMap m = clip_arrays();
  m.erase("poses");
  expect_amass_error(m, "missing key 'poses'");
}

TEST(AmassMalformed, MissingFrameRate) {
  NpyMap m = clip_arrays();
  m.erase("mocap_framerate");
  expect_amass_error(m, "missing key 'mocap_framerate' (or 'mocap_frame_rate')");
}

TEST(AmassMalformed, MissingGender) {
  NpyMap m = clip_arrays();
  m.erase("gender");
  expect_amass_error(m, "missing key 'gender'");
}

TEST(AmassMalformed, PosesTooNarrow) {
  NpyMap m = clip_arrays();
  m["poses"] = NpyArray::from_f8({10, 60}, std::vector<double>(600, 0.0));
  expect_amass_error(m, "D >= 66");
}

TEST(AmassMalformed, PosesNot2D) {
  NpyMap m = clip_arrays();
  m["poses"] = NpyArray::from_f8({1560}, std::vector<double>(1560, 0.0));
  expect_amass_error(m, "got 1560");
}

TEST(AmassMalformed, TransShapeMismatch) {
  NpyMap m = clip_arrays();
  m["trans"] = NpyArray::from_f8({9, 3}, std::vector<double>(27, 0.0));
  expect_amass_error(m, "trans: expected 10 x 3 (one row per pose), got 9 x 3");
}

TEST(AmassMalformed, NanInTrans) {
  NpyMap m = clip_arrays();
  std::vector<double> t(30, 0.0);
  t[17] = std::nan("");
  m["trans"] = NpyArray::from_f8({10, 3}, t);
  expect_amass_error(m, "trans: non-finite value at element 17");
}

TEST(AmassMalformed, InfInPoses) {
  NpyMap m = clip_arrays();
  std::vector<double> p(1560, 0.0);
  p[3] = INFINITY;
  m["poses"] = NpyArray::from_f8({10, 156}, p);
  expect_amass_error(m, "poses: non-finite value at element 3");
}

TEST(AmassMalformed, ZeroFrameRate) {
  NpyMap m = clip_arrays();
  const double zero[] = {0.0};
  m["mocap_framerate"] = NpyArray::from_f8({}, zero);
  expect_amass_error(m, "frame rate must be positive");
}

TEST(AmassMalformed, FrameRateNotScalar) {
  NpyMap m = clip_arrays();
  const double two[] = {30.0, 60.0};
  m["mocap_framerate"] = NpyArray::from_f8({2}, two);
  expect_amass_error(m, "expected a single number");
}

TEST(AmassMalformed, PosesAsStrings) {
  NpyMap m = clip_arrays();
  const std::string s[] = {"x"};
  m["poses"] = NpyArray::from_unicode({1, 1}, s);
  expect_amass_error(m, "D >= 66");
  m["poses"] = NpyArray::from_unicode({10, 66}, std::vector<std::string>(660, "x"));
  expect_amass_error(m, "poses: expected numbers, got dtype '<U1'");
}

TEST(AmassMalformed, NumericGender) {
  NpyMap m = clip_arrays();
  const int32_t one[] = {1};
  m["gender"] = NpyArray::from_i4({}, one);
  expect_amass_error(m, "gender: expected strings");
}

TEST(AmassMalformed, FixtureWriterRefusesBadClips) {
  TempDir dir;
  AmassClip c = make_clip(3, 156, 30);
  c.trans.pop_back();
  EXPECT_THROW(write_amass_fixture(dir / "x.npz", c), teach::Error);
  c = make_clip(3, 156, 30);
  c.gender = "androgynous";
  EXPECT_THROW(write_amass_fixture(dir / "x.npz", c), teach::Error);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

// ---- resampling ----

TEST(Resample, From120To30ByHand) {
  // 61 frames at 120 fps: int(0.25 * 61) = 15 picks over [0, 60], step 60/14 = 4.2857...
  const std::vector<int64_t> want = {0, 4, 8, 12, 17, 21, 25, 30, 34, 38, 42, 47, 51, 55, 60};
  EXPECT_EQ(resample_indices(61, 120), want);
}

TEST(Resample, ThirtyFpsIsIdentity) {
  const auto idx = resample_indices(45, 30);
  ASSERT_EQ(idx.size(), 45u);
  for (int64_t i = 0; i < 45; ++i) EXPECT_EQ(idx[i], i);
}

TEST(Resample, ShortClipsAreRejected) {
  // 0.4 s at 120 fps.
  try {
    resample_indices(48, 120);
    ADD_FAILURE();
  } catch (const teach::Error& e) {
    EXPECT_NE(std::string(e.what()).find("clip too short"), std::string::npos) << e.what();
  }
  EXPECT_EQ(resample_indices(60, 120).size(), 15u);  // exactly 0.5 s is kept
  EXPECT_THROW(resample_indices(14, 30), teach::Error);
}

TEST(Resample, RefusesUpsamplingAndBadRates) {
  EXPECT_THROW(resample_indices(100, 24), teach::Error);
  EXPECT_THROW(resample_indices(100, 0), teach::Error);
  EXPECT_THROW(resample_indices(100, std::nan("")), teach::Error);
  EXPECT_THROW(resample_indices(-1, 120), teach::Error);
}

TEST(Resample, MatchesNumpyLinspace) {
  const std::vector<std::pair<int64_t, double>> cases = {{61, 120},   {1000, 120},  {3070, 100}, {777, 59.94},
                                                         {60, 59},    {12345, 250}, {301, 60},   {4511, 120},
                                                         {150, 30.5}, {97, 50}};
  const auto want = numpy_indices(cases);
  ASSERT_EQ(want.size(), cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i)
    EXPECT_EQ(resample_indices(cases[i].first, cases[i].second), want[i]) << cases[i].first << " @ " << cases[i].second;
}

}  // namespace
}  // namespace teach::data
