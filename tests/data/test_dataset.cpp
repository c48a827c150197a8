#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "dataset_fixture.h"
#include "teach/core/error.h"
#include "teach/data/dataset.h"
#include "teach/data/dataset_motion.h"
#include "teach/formats/npy.h"
#include "teach/formats/zip_archive.h"
#include "test_util.h"

using namespace teach::data;
using namespace teach::formats;

namespace {

// Refused the same way whether the frames are read into memory or left in the file.
void expect_refused(const std::filesystem::path& p, const std::string& needle) {
  for (auto storage : {FrameStorage::memory, FrameStorage::in_file}) {
    try {
      load_dataset(p, storage);
      ADD_FAILURE() << "accepted a bad dataset, expected: " << needle;
    } catch (const teach::Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
}

std::vector<float> all_frames(const Dataset& ds, std::vector<float>* trans) {
  std::vector<float> rot(size_t(ds.total_frames() * 132));
  trans->resize(size_t(ds.total_frames() * 3));
  ds.read_frames(0, ds.total_frames(), rot.data(), trans->data());
  return rot;
}

}  // namespace

TEST(Dataset, RoundTrip) {
  teach::test::TempDir dir;
  const auto ds = teach::fixtures::tiny_dataset();
  save_dataset(dir / "d.npz", ds);
  const auto back = load_dataset(dir / "d.npz");
  ASSERT_EQ(back.clips.size(), 2u);
  EXPECT_EQ(back.clips[1].name, "b/clip2");
  EXPECT_EQ(back.clips[1].text, "sit down");
  EXPECT_TRUE(back.clips[1].val);
  EXPECT_EQ(back.rot6d, ds.rot6d);
  EXPECT_EQ(back.trans, ds.trans);
  ASSERT_EQ(back.pairs.size(), 2u);
  EXPECT_EQ(back.pairs[0].t_begin, 20);
  EXPECT_EQ(back.pairs[0].b_begin, 25);
  EXPECT_TRUE(back.pairs[0].from_transition);
  EXPECT_EQ(back.pairs[0].text_b, "turn");
  EXPECT_EQ(back.segments[1].end, 40);
  EXPECT_EQ(back.mean, ds.mean);
  EXPECT_EQ(back.meta["note"], "test");
  EXPECT_EQ(back.meta["format"], kDatasetFormat);
}

TEST(Dataset, FramesReadInPlaceEqualTheArrays) {
  teach::test::TempDir dir;
  const auto ds = teach::fixtures::tiny_dataset();
  save_dataset(dir / "d.npz", ds);
  // The frame members are stored (readable in place), the rest deflated.
  EXPECT_TRUE(open_stored_member(dir / "d.npz", "rot6d.npy", "rot6d"));
  EXPECT_TRUE(open_stored_member(dir / "d.npz", "trans.npy", "trans"));
  EXPECT_FALSE(open_stored_member(dir / "d.npz", "clip_name.npy", "clip_name"));
  const auto in_file = load_dataset(dir / "d.npz", FrameStorage::in_file);
  ASSERT_TRUE(in_file.frame_file);
  EXPECT_TRUE(in_file.rot6d.empty());
  EXPECT_TRUE(in_file.trans.empty());
  EXPECT_EQ(in_file.total_frames(), ds.total_frames());
  EXPECT_EQ(in_file.pairs.size(), ds.pairs.size());
  std::vector<float> trans;
  EXPECT_EQ(all_frames(in_file, &trans), ds.rot6d);
  EXPECT_EQ(trans, ds.trans);
  // A window in the middle, and whole clips as training reads them.
  std::vector<float> rot(7 * 132), tr(7 * 3);
  in_file.read_frames(33, 7, rot.data(), tr.data());
  EXPECT_EQ(rot, std::vector<float>(ds.rot6d.begin() + 33 * 132, ds.rot6d.begin() + 40 * 132));
  EXPECT_EQ(tr, std::vector<float>(ds.trans.begin() + 33 * 3, ds.trans.begin() + 40 * 3));
  for (int32_t c = 0; c < int32_t(ds.clips.size()); ++c) {
    const auto a = clip_motion(ds, c, 0, ds.clips[c].frames), b = clip_motion(in_file, c, 0, ds.clips[c].frames);
    ASSERT_EQ(a.frames(), b.frames());
    for (size_t i = 0; i < a.rots.size(); ++i) ASSERT_EQ(a.rots[i].m, b.rots[i].m) << "clip " << c << " rot " << i;
    for (size_t t = 0; t < a.trans.size(); ++t) ASSERT_EQ(a.trans[t], b.trans[t]) << "clip " << c << " frame " << t;
  }
  // The loader thread and the main thread read at once.
  std::vector<float> t1, t2, r1, r2;
  std::thread other([&] {
    for (int i = 0; i < 50; ++i) r1 = all_frames(in_file, &t1);
  });
  for (int i = 0; i < 50; ++i) r2 = all_frames(in_file, &t2);
  other.join();
  EXPECT_EQ(r1, ds.rot6d);
  EXPECT_EQ(r2, ds.rot6d);
  EXPECT_THROW(in_file.read_frames(85, 6, rot.data(), tr.data()), teach::Error);  // 90 frames
  EXPECT_THROW(save_dataset(dir / "again.npz", in_file), teach::Error);           // frames not in memory
}

TEST(Dataset, FilesWithEveryMemberDeflatedStillLoad) {
  // Written before the frame members were stored: in_file reads their frames into memory.
  teach::test::TempDir dir;
  const auto ds = teach::fixtures::tiny_dataset();
  save_dataset(dir / "d.npz", ds);
  write_npz(dir / "old.npz", load_npz(dir / "d.npz"), true);
  EXPECT_FALSE(open_stored_member(dir / "old.npz", "rot6d.npy", "rot6d"));
  const auto back = load_dataset(dir / "old.npz", FrameStorage::in_file);
  EXPECT_FALSE(back.frame_file);
  EXPECT_EQ(back.rot6d, ds.rot6d);
  EXPECT_EQ(back.trans, ds.trans);
}

TEST(Dataset, SameInputSameBytes) {
  teach::test::TempDir dir;
  save_dataset(dir / "a.npz", teach::fixtures::tiny_dataset());
  save_dataset(dir / "b.npz", teach::fixtures::tiny_dataset());
  EXPECT_EQ(teach::test::read_text(dir / "a.npz"), teach::test::read_text(dir / "b.npz"));
}

TEST(Dataset, RefusesCorruptedFiles) {
  teach::test::TempDir dir;
  save_dataset(dir / "d.npz", teach::fixtures::tiny_dataset());
  const std::string good = teach::test::read_text(dir / "d.npz");
  // Truncated.
  teach::test::write_text(dir / "t.npz", good.substr(0, good.size() / 2));
  EXPECT_THROW(load_dataset(dir / "t.npz"), teach::Error);
  // A member changed behind the checksum's back: rewrite one array, keep the old meta.
  auto m = load_npz(dir / "d.npz");
  std::vector<float> tr(90 * 3, 0.75f);
  m["trans"] = NpyArray::from_f4({90, 3}, tr);
  write_npz(dir / "c.npz", m, true);
  expect_refused(dir / "c.npz", "checksum mismatch");
  const std::vector<std::string> frames = {"rot6d", "trans"};
  write_npz(dir / "cs.npz", m, true, frames);  // the same with the frames stored, as written
  expect_refused(dir / "cs.npz", "checksum mismatch");
  // Not a dataset at all.
  NpyMap other;
  const std::vector<double> v = {1, 2};
  other["x"] = NpyArray::from_f8({2}, v);
  write_npz(dir / "o.npz", other, false);
  expect_refused(dir / "o.npz", "missing member 'meta'");
  // A future version.
  auto m2 = load_npz(dir / "d.npz");
  auto meta = nlohmann::json::parse(m2["meta"].scalar_string());
  meta["version"] = 99;
  const std::vector<std::string> mt = {meta.dump()};
  m2["meta"] = NpyArray::from_unicode({}, mt);
  write_npz(dir / "v.npz", m2, true);
  expect_refused(dir / "v.npz", "version 99 is not supported");
  // Missing file.
  EXPECT_THROW(load_dataset(dir / "nope.npz"), teach::Error);
}

TEST(Dataset, RefusesInconsistentContent) {
  teach::test::TempDir dir;
  auto ds = teach::fixtures::tiny_dataset();
  ds.pairs[0].b_end = 60;  // beyond clip 0's 50 frames
  save_dataset(dir / "p.npz", ds);
  expect_refused(dir / "p.npz", "lies outside its clip");
  ds = teach::fixtures::tiny_dataset();
  ds.clips[1].start = 49;
  save_dataset(dir / "s.npz", ds);
  expect_refused(dir / "s.npz", "does not follow");
  ds = teach::fixtures::tiny_dataset();
  ds.trans[5] = std::nanf("");
  save_dataset(dir / "n.npz", ds);
  expect_refused(dir / "n.npz", "non-finite");
  ds = teach::fixtures::tiny_dataset();
  ds.mean.pop_back();
  EXPECT_THROW(save_dataset(dir / "m.npz", ds), teach::Error);
}

TEST(Dataset, SplitIsDeterministic) {
  EXPECT_EQ(split_is_val("cmu_cgspeed_daz/02_01", 15), split_is_val("cmu_cgspeed_daz/02_01", 15));
  int val = 0;
  for (int i = 0; i < 1000; ++i) val += split_is_val("clip" + std::to_string(i), 15);
  EXPECT_GT(val, 100);
  EXPECT_LT(val, 200);
  EXPECT_FALSE(split_is_val("anything", 0));
  EXPECT_TRUE(split_is_val("anything", 100));
}

TEST(Dataset, PairSourcesAndWeights) {
  teach::test::TempDir dir;
  auto ds = teach::fixtures::tiny_dataset();
  ds.pairs[0].weight = 2.5;
  save_dataset(dir / "d.npz", ds);
  const auto back = load_dataset(dir / "d.npz");
  EXPECT_EQ(back.pairs[0].source, PairSource::action_change);
  EXPECT_EQ(back.pairs[0].weight, 2.5);
  EXPECT_EQ(back.pairs[1].source, PairSource::window);
  EXPECT_EQ(back.pairs[1].weight, 1.0);
  // A file written before these members (its checksum over what it has): every pair a window of
  // weight 1.
  auto m = load_npz(dir / "d.npz");
  m.erase("pair_source");
  m.erase("pair_weight");
  auto meta = nlohmann::json::parse(m["meta"].scalar_string());
  meta["checksum"] = std::to_string(dataset_checksum(m));
  const std::vector<std::string> mt = {meta.dump()};
  m["meta"] = NpyArray::from_unicode({}, mt);
  write_npz(dir / "old.npz", m, true);
  const auto old = load_dataset(dir / "old.npz");
  for (const auto& p : old.pairs) {
    EXPECT_EQ(p.source, PairSource::window);
    EXPECT_EQ(p.weight, 1.0);
  }
  // Bad weights and sources are refused.
  ds.pairs[0].weight = -1;
  save_dataset(dir / "w.npz", ds);
  expect_refused(dir / "w.npz", "weight that is not a finite number >= 0");
  ds.pairs[0].weight = 0, ds.pairs[1].weight = 0;
  save_dataset(dir / "z.npz", ds);
  expect_refused(dir / "z.npz", "every pair has weight 0");
  auto m2 = load_npz(dir / "d.npz");
  const std::vector<std::string> src = {"window", "guess"};
  m2["pair_source"] = NpyArray::from_unicode({2}, src);
  auto meta2 = nlohmann::json::parse(m2["meta"].scalar_string());
  meta2["checksum"] = std::to_string(dataset_checksum(m2));
  const std::vector<std::string> mt2 = {meta2.dump()};
  m2["meta"] = NpyArray::from_unicode({}, mt2);
  write_npz(dir / "s.npz", m2, true);
  expect_refused(dir / "s.npz", "unknown pair source 'guess'");
}
