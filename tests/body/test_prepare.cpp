#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "babel_fixture.h"
#include "teach/data/amass.h"
#include "teach/data/babel.h"
#include "teach/data/dataset_motion.h"
#include "teach/features/rfeats.h"
#include "teach/prepare/prepare.h"
#include "test_util.h"

using namespace teach;

TEST(Prepare, BabelAmassFixturesEndToEnd) {
  // Format-faithful fixtures: a BABEL json in the real layout and AMASS npz files at its feat_p
  // paths (120 fps, so resampling runs), for every sequence but one.
  test::TempDir dir;
  fixtures::write_babel_fixture(dir / "val.json");
  const auto babel = data::load_babel(dir / "val.json");
  int written = 0;
  for (const auto& seq : babel.sequences) {
    if (!seq.frame_ann || written == 3) continue;
    data::AmassClip clip;
    clip.fps = 120;
    clip.frames = int64_t(seq.dur * 120) + 8;
    clip.pose_dim = 156;
    clip.poses.assign(size_t(clip.frames * 156), 0.0);
    clip.trans.assign(size_t(clip.frames * 3), 0.0);
    for (int64_t f = 0; f < clip.frames; ++f) {
      clip.poses[f * 156 + 0] = M_PI / 2;  // standing in the Z-up world
      clip.trans[f * 3 + 0] = 0.01 * double(f);
      clip.trans[f * 3 + 2] = 0.9;
    }
    clip.gender = "neutral";
    const auto path = dir.path() / "amass" / seq.feat_p;
    std::filesystem::create_directories(path.parent_path());
    data::write_amass_fixture(path, clip);
    ++written;
  }
  ASSERT_GT(written, 0);
  prepare::BabelReport rep;
  const auto ds = prepare::prepare_babel_amass({"", dir / "val.json", dir.path() / "amass"}, rep);
  EXPECT_EQ(rep.clips, written);
  EXPECT_EQ(rep.missing_amass, rep.with_frame_labels - written);
  ASSERT_FALSE(ds.pairs.empty());
  EXPECT_EQ(int64_t(ds.pairs.size()), rep.pairs);
  // Every clip is val (it came from --babel-val) and 30 fps.
  for (const auto& c : ds.clips) EXPECT_TRUE(c.val);
  // The pairs match the BABEL rules applied to the resampled length.
  const auto& c0 = ds.clips[0];
  const auto* seq = babel.find(c0.name.substr(6));
  ASSERT_NE(seq, nullptr);
  int64_t expected = 0;
  for (const auto& p : data::sequence_pairs(*seq, c0.frames)) expected += data::accepted(p, data::kEvalLimits);
  int64_t got = 0;
  for (const auto& p : ds.pairs) got += p.clip == 0;
  EXPECT_EQ(got, expected);
  // Features of a pair: constant root height 0.9, walking 0.01 m per 120 fps frame = 0.04 per 30 fps frame.
  const auto f = data::pair_features(ds, ds.pairs[0]);
  constexpr size_t kDim = 135;
  const auto& p0 = ds.pairs[0];
  ASSERT_EQ(f.size(), size_t(p0.b_end - p0.a_begin) * kDim);
  ASSERT_GT(f.size(), 3 * kDim);
  EXPECT_NEAR(f[3 * kDim + 0], 0.9, 1e-6);
  EXPECT_NEAR(std::hypot(f[3 * kDim + 1], f[3 * kDim + 2]), 0.04, 1e-3);
  // The pair's motion is the clip's frames: a 30 fps walk of 0.04 m per frame at height 0.9.
  const auto m = data::clip_motion(ds, p0.clip, p0.a_begin, p0.b_end);
  ASSERT_EQ(m.frames(), p0.b_end - p0.a_begin);
  ASSERT_EQ(m.rots.size(), size_t(m.frames()) * 22);
  EXPECT_NEAR(m.trans[1].x - m.trans[0].x, 0.04, 1e-6);
  EXPECT_NEAR(m.trans[0].z, 0.9, 1e-6);
  // Saved and loaded, identical.
  data::save_dataset(dir / "ds.npz", ds);
  const auto back = data::load_dataset(dir / "ds.npz");
  EXPECT_EQ(back.pairs.size(), ds.pairs.size());
  EXPECT_EQ(back.trans, ds.trans);
}

TEST(Prepare, BvhCorpusSubsetIsDeterministic) {
  // Three real clips of three rigs, through a labels table of our own.
  test::TempDir dir;
  const auto mocap = test::shared_path("data/mocap");
  std::ofstream(dir / "labels.tsv") << "file\trig\ttext\n"
                                    << (mocap / "bvh/cmu_cgspeed_max/131_01.bvh").string()
                                    << "\tcmu_max\tStart Walk Stop\n"
                                    << (mocap / "bvh/deepmimic/humanoid3d_walk.bvh").string()
                                    << "\tdeepmimic_humanoid3d\twalk\n"
                                    << (mocap / "bvh/assimp_boxing/Boxing_Toes.bvh").string() << "\tboxing\tboxing\n";
  prepare::BvhCorpusOptions opt;
  opt.labels = dir / "labels.tsv";
  opt.rigs_dir = test::source_path("data/rigs");
  std::vector<prepare::ClipReport> report;
  auto ds = prepare::prepare_bvh_corpus(opt, report);
  ASSERT_EQ(report.size(), 3u);
  for (const auto& r : report) {
    EXPECT_TRUE(r.kept) << r.name << ": " << r.reason;
    EXPECT_LT(r.quality.bone_mean_deg, 5.0);
    EXPECT_LT(r.quality.root_error_m, 0.03);
  }
  EXPECT_EQ(ds.clips.size(), 3u);
  // Pairs are consecutive windows of 30..90 frames.
  for (const auto& p : ds.pairs) {
    EXPECT_EQ(p.t_begin, p.b_begin);
    EXPECT_GE(p.t_begin - p.a_begin, 30);
    EXPECT_LE(p.t_begin - p.a_begin, 90);
    EXPECT_GE(p.b_end - p.b_begin, 30);
    EXPECT_EQ(p.text_a, ds.clips[p.clip].text);
  }
  // The boxing clip (30.7 s) gives many pairs; statistics are finite with some spread.
  EXPECT_GT(ds.pairs.size(), 10u);
  EXPECT_GT(ds.std[0], 0.0);
  data::save_dataset(dir / "a.npz", ds);
  report.clear();
  data::save_dataset(dir / "b.npz", prepare::prepare_bvh_corpus(opt, report));
  EXPECT_EQ(test::read_text(dir / "a.npz"), test::read_text(dir / "b.npz"));
}
