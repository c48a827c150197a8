#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include "babel_fixture.h"
#include "teach/body/fk.h"
#include "teach/body/foot_strikes.h"
#include "teach/data/amass.h"
#include "teach/data/babel.h"
#include "teach/data/dataset_motion.h"
#include "teach/features/rfeats.h"
#include "teach/prepare/label.h"
#include "teach/prepare/label_corpus.h"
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
  const auto f = data::pair_features(ds, ds.pairs[0]).feats;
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
  opt.labels = {dir / "labels.tsv"};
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
  // Pairs are consecutive windows of 30..90 frames (15..half the clip in clips under 180 frames).
  for (const auto& p : ds.pairs) {
    const int64_t F = ds.clips[p.clip].frames;
    const int64_t lo = F >= 180 ? 30 : 15, hi = std::min<int64_t>(90, F / 2);
    EXPECT_EQ(p.t_begin, p.b_begin);
    EXPECT_GE(p.t_begin - p.a_begin, lo);
    EXPECT_LE(p.t_begin - p.a_begin, hi);
    EXPECT_GE(p.b_end - p.b_begin, lo);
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

TEST(Prepare, WindowCutsReachShortClips) {
  // Long clips: windows of 30..90 frames; the remainder joins when it is a window itself.
  for (int64_t F : {180, 500, 3000}) {
    const auto cuts = prepare::window_cuts(F, "long" + std::to_string(F), 30, 90);
    ASSERT_GE(cuts.size(), 3u);
    for (size_t k = 1; k < cuts.size(); ++k) {
      EXPECT_GE(cuts[k] - cuts[k - 1], 30);
      EXPECT_LE(cuts[k] - cuts[k - 1], 90);
    }
    EXPECT_LE(cuts.back(), F);
    EXPECT_GT(cuts.back(), F - 90);
  }
  // Hand cases: 30 frames = two windows of exactly 15 (one pair); 29 frames = no pair;
  // 45 frames: windows of 15..22, at least one pair.
  EXPECT_EQ(prepare::window_cuts(30, "a", 30, 90), (std::vector<int64_t>{0, 15, 30}));
  EXPECT_EQ(prepare::window_cuts(29, "a", 30, 90), (std::vector<int64_t>{0}));
  const auto c45 = prepare::window_cuts(45, "b", 30, 90);
  ASSERT_GE(c45.size(), 3u);
  for (size_t k = 1; k < c45.size(); ++k) {
    EXPECT_GE(c45[k] - c45[k - 1], 15);
    EXPECT_LE(c45[k] - c45[k - 1], 22);
  }
  // Seeded by the name: the same name gives the same cuts.
  EXPECT_EQ(prepare::window_cuts(700, "x", 30, 90), prepare::window_cuts(700, "x", 30, 90));
}

TEST(Prepare, WindowCutsStartAtAnchorsWhereOneFits) {
  // Anchors every 35 frames from frame 10 (a gait's left-foot strikes): every cut but the last
  // is an anchor, the first is the first anchor.
  std::vector<int64_t> anchors;
  for (int64_t a = 10; a < 400; a += 35) anchors.push_back(a);
  const auto cuts = prepare::window_cuts(400, "gait", 30, 90, anchors);
  ASSERT_GE(cuts.size(), 4u);
  EXPECT_EQ(cuts[0], 10);
  for (size_t k = 0; k + 1 < cuts.size(); ++k)
    EXPECT_TRUE(std::binary_search(anchors.begin(), anchors.end(), cuts[k])) << "cut " << k << " at " << cuts[k];
  for (size_t k = 1; k < cuts.size(); ++k) {
    EXPECT_GE(cuts[k] - cuts[k - 1], 30);
    EXPECT_LE(cuts[k] - cuts[k - 1], 90);
  }
  // Where no anchor ends a window (a gap of 290 frames), lengths are drawn as without anchors.
  const std::vector<int64_t> sparse = {5, 295};
  const auto gap = prepare::window_cuts(400, "gap", 30, 90, sparse);
  EXPECT_EQ(gap[0], 5);
  for (size_t k = 1; k < gap.size(); ++k) {
    EXPECT_GE(gap[k] - gap[k - 1], 30);
    EXPECT_LE(gap[k] - gap[k - 1], 90);
  }
  // A 92-frame clip (windows of 30..46) whose only anchor, at 40, leaves room for one window and
  // a remainder under 30: no pair from the anchor, so the plain cuts (a pair) are kept.
  const std::vector<int64_t> late = {40};
  EXPECT_EQ(prepare::window_cuts(92, "short", 30, 90, late), prepare::window_cuts(92, "short", 30, 90));
  EXPECT_GE(prepare::window_cuts(92, "short", 30, 90).size(), 3u);
  // No anchors: the cuts of the plain draw.
  EXPECT_EQ(prepare::window_cuts(700, "x", 30, 90, std::vector<int64_t>{}), prepare::window_cuts(700, "x", 30, 90));
}

namespace {

// A two-table corpus in temp folders, each table with paths relative to itself: a real short
// DeepMimic run (0.83 s: 25 frames at 30 fps, too short for a pair), a real walk and its real
// mirror file, and a CMU clip whose text names a side.
struct TwoTables {
  test::TempDir dir;
  prepare::BvhCorpusOptions opt;
  TwoTables() {
    const auto mocap = test::shared_path("data/mocap/bvh");
    for (const char* sub : {"a/bvh", "b/clips"}) std::filesystem::create_directories(dir / sub);
    for (const char* f : {"humanoid3d_long_walk1.bvh", "humanoid3d_long_walk1_mirror.bvh", "humanoid3d_run.bvh"})
      std::filesystem::copy_file(mocap / "deepmimic" / f, dir / "a/bvh" / f);
    std::filesystem::copy_file(mocap / "cmu_cgspeed_max/131_01.bvh", dir / "b/clips/131_01.bvh");
    std::ofstream(dir / "a/labels.tsv")
        << "file\trig\ttext\n"
        << "bvh/humanoid3d_long_walk1.bvh\tdeepmimic_humanoid3d\twalk\n"
        << "bvh/humanoid3d_long_walk1_mirror.bvh\tdeepmimic_humanoid3d\twalk (mirrored)\n"
        << "bvh/humanoid3d_run.bvh\tdeepmimic_humanoid3d\trun\n";
    std::ofstream(dir / "b/labels.tsv") << "file\trig\ttext\nclips/131_01.bvh\tcmu_max\tstart, turn left, stop\n";
    opt.labels = {dir / "a/labels.tsv", dir / "b/labels.tsv"};
    opt.rigs_dir = test::source_path("data/rigs");
  }
  const data::DatasetClip* clip(const data::Dataset& ds, const std::string& name) const {
    for (const auto& c : ds.clips)
      if (c.name == name) return &c;
    return nullptr;
  }
};

}  // namespace

TEST(Prepare, SeveralTablesMirroringAndMirrorFiles) {
  TwoTables t;
  t.opt.mirror = true;
  t.opt.val_percent = 50;
  std::vector<prepare::ClipReport> report;
  const auto ds = prepare::prepare_bvh_corpus(t.opt, report);
  ASSERT_EQ(report.size(), 4u);
  for (const auto& r : report) EXPECT_TRUE(r.kept) << r.name << ": " << r.reason;
  // Paths resolved against each table's folder; the mirror file keeps its base text and is
  // not mirrored again (its mirror is the base clip); every other clip gains a mirrored twin.
  const auto* walk = t.clip(ds, "humanoid3d_long_walk1");
  const auto* walk_file_mirror = t.clip(ds, "humanoid3d_long_walk1_mirror");
  const auto* walk_twin = t.clip(ds, "humanoid3d_long_walk1~mirrored");
  const auto* turn = t.clip(ds, "clips/131_01");
  const auto* turn_twin = t.clip(ds, "clips/131_01~mirrored");
  ASSERT_TRUE(walk && walk_file_mirror && walk_twin && turn && turn_twin);
  EXPECT_EQ(t.clip(ds, "humanoid3d_long_walk1_mirror~mirrored"), nullptr);
  EXPECT_EQ(ds.clips.size(), 7u);  // 4 clips + 3 mirrored twins
  EXPECT_EQ(walk_file_mirror->text, "walk");
  EXPECT_EQ(turn->text, "start, turn left, stop");
  EXPECT_EQ(turn_twin->text, "start, turn right, stop");
  // Mirrors stay in their base clip's split (a clip and its mirror are one recording).
  EXPECT_EQ(walk->val, walk_file_mirror->val);
  EXPECT_EQ(walk->val, walk_twin->val);
  EXPECT_EQ(turn->val, turn_twin->val);
  // The twin is the mirrored motion: the root reflected across x = 0 (up to the 3.6 mm
  // asymmetry of SMPL's pelvis offset, which the translation absorbs), same frame count.
  ASSERT_EQ(turn->frames, turn_twin->frames);
  for (int64_t f : {int64_t(0), turn->frames / 2, turn->frames - 1}) {
    const auto* a = &ds.trans[size_t((turn->start + f) * 3)];
    const auto* b = &ds.trans[size_t((turn_twin->start + f) * 3)];
    EXPECT_NEAR(b[0], -a[0], 4e-3);
    EXPECT_NEAR(b[1], a[1], 4e-3);
    EXPECT_NEAR(b[2], a[2], 4e-3);
  }
  // The 25-frame run has no pair; the other clips have pairs of their own text.
  for (const auto& p : ds.pairs) {
    EXPECT_NE(p.text_a, "run");
    EXPECT_EQ(p.text_a, ds.clips[p.clip].text);
  }
  EXPECT_EQ(ds.meta["mirrored"], true);
}

TEST(Prepare, TimeSplitHoldsOutEveryClipsTail) {
  TwoTables t;
  t.opt.split = prepare::SplitBy::time;
  t.opt.val_percent = 20;
  std::vector<prepare::ClipReport> report;
  const auto ds = prepare::prepare_bvh_corpus(t.opt, report);
  // Every clip long enough (tail >= 30 frames, head >= 30) is cut into a training head and a
  // held-out tail of 20 % of its frames; the short run trains whole.
  for (const char* name : {"humanoid3d_long_walk1", "humanoid3d_long_walk1_mirror", "clips/131_01"}) {
    const auto* head = t.clip(ds, name);
    const auto* tail = t.clip(ds, std::string(name) + "#heldout");
    ASSERT_TRUE(head && tail) << name;
    EXPECT_FALSE(head->val);
    EXPECT_TRUE(tail->val);
    EXPECT_EQ(head->text, tail->text);
    EXPECT_EQ(tail->frames, (head->frames + tail->frames) * 20 / 100);
    EXPECT_EQ(tail->start, head->start + head->frames);  // the tail follows its head
  }
  const auto* run = t.clip(ds, "humanoid3d_run");
  ASSERT_TRUE(run);
  EXPECT_FALSE(run->val);
  EXPECT_EQ(t.clip(ds, "humanoid3d_run#heldout"), nullptr);
  EXPECT_EQ(ds.meta["split"], "time");
}

TEST(Prepare, SpeedAugmentationAddsRetimedTrainingParts) {
  TwoTables t;
  t.opt.split = prepare::SplitBy::time;
  t.opt.val_percent = 20;
  t.opt.mirror = true;
  t.opt.speeds = {0.9, 1.1};
  std::vector<prepare::ClipReport> report;
  const auto ds = prepare::prepare_bvh_corpus(t.opt, report);
  for (const std::string name : {"clips/131_01", "clips/131_01~mirrored"}) {
    const auto* head = t.clip(ds, name);
    ASSERT_TRUE(head) << name;
    for (const auto& [speed, tenths, tag] : {std::tuple{0.9, 9, "~x0.9"}, std::tuple{1.1, 11, "~x1.1"}}) {
      // The training head played at `speed`: same text, trained on, and no held-out twin.
      const auto* fast = t.clip(ds, name + tag);
      ASSERT_TRUE(fast) << name << tag;
      EXPECT_EQ(t.clip(ds, name + tag + "#heldout"), nullptr);
      EXPECT_FALSE(fast->val);
      EXPECT_EQ(fast->text, head->text);
      EXPECT_EQ(fast->frames, 10 * (head->frames - 1) / tenths + 1);  // floor((F - 1) / speed) + 1, exactly
      // Its frame k is the head's frame k * speed: the root positions agree (to the linear
      // interpolation between frames: under a millimetre at 30 fps).
      for (int64_t k : {int64_t(0), fast->frames / 3, fast->frames - 1}) {
        const double src = double(k) * speed;
        const int64_t f0 = int64_t(src), f1 = std::min(f0 + 1, head->frames - 1);
        for (int a = 0; a < 3; ++a) {
          const double lerp = ds.trans[size_t((head->start + f0) * 3 + a)] +
                              (src - double(f0)) * (ds.trans[size_t((head->start + f1) * 3 + a)] -
                                                    ds.trans[size_t((head->start + f0) * 3 + a)]);
          EXPECT_NEAR(ds.trans[size_t((fast->start + k) * 3 + a)], lerp, 1e-5) << name << tag << " frame " << k;
        }
      }
      int64_t pairs = 0;
      for (const auto& p : ds.pairs) pairs += &ds.clips[p.clip] == fast;
      EXPECT_GT(pairs, 0) << name << tag;
    }
  }
  // The held-out parts are only the real ones: a tail per clip long enough, mirrors included.
  int64_t val = 0;
  for (const auto& c : ds.clips) val += c.val;
  EXPECT_EQ(val, 5);  // the walk, its mirror file, 131_01, and the mirrored twins of the walk and 131_01
  EXPECT_EQ(ds.meta["speeds"], nlohmann::json({0.9, 1.1}));
  // A speed given twice, or 1, would add the same motion twice.
  for (const auto& speeds : {std::vector<double>{1.1, 1.1}, std::vector<double>{1.0}, std::vector<double>{5.0}}) {
    t.opt.speeds = speeds;
    EXPECT_THROW(prepare::prepare_bvh_corpus(t.opt, report), Error) << speeds[0];
  }
}

TEST(Prepare, DuplicateClipNamesAcrossTablesAreRefused) {
  TwoTables t;
  t.opt.labels.push_back(t.opt.labels[0]);
  std::vector<prepare::ClipReport> report;
  try {
    prepare::prepare_bvh_corpus(t.opt, report);
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("two clips are named 'humanoid3d_long_walk1'"), std::string::npos) << e.what();
  }
}

TEST(Prepare, LeadingTPoseIsDropped) {
  // AnimatedDrawings' wave_hello starts with 2.4 s of T-pose (arms straight out) before the
  // actor moves: prepare drops those frames, --keep-tpose (trim_tpose = false) keeps them.
  test::TempDir dir;
  const auto clip = test::shared_path("data/mocap_extra/bvh/animdrawings_fair1/wave_hello.bvh");
  std::ofstream(dir / "labels.tsv") << "file\trig\ttext\n" << clip.string() << "\tanimdrawings_fair1\twave hello\n";
  prepare::BvhCorpusOptions opt;
  opt.labels = {dir / "labels.tsv"};
  opt.rigs_dir = test::source_path("data/rigs");
  std::vector<prepare::ClipReport> trimmed, kept;
  const auto a = prepare::prepare_bvh_corpus(opt, trimmed);
  opt.trim_tpose = false;
  const auto b = prepare::prepare_bvh_corpus(opt, kept);
  ASSERT_TRUE(trimmed.at(0).kept && kept.at(0).kept);
  EXPECT_GT(trimmed[0].tpose_frames, 30);
  EXPECT_EQ(kept[0].tpose_frames, 0);
  EXPECT_EQ(a.clips.at(0).frames + trimmed[0].tpose_frames, b.clips.at(0).frames);
  // What is left starts where the T-pose ended: the same frame as the untrimmed clip's.
  const size_t f = size_t(trimmed[0].tpose_frames);
  for (int k = 0; k < 132; ++k) EXPECT_FLOAT_EQ(a.rot6d[size_t(k)], b.rot6d[f * 132 + size_t(k)]);
}

TEST(Prepare, LeftFootStrikeWindowsStartWhereTheLeftFootLands) {
  // A real walk (DeepMimic's long walk, retargeted): its left foot lands every stride, so every
  // cut of its windows is a landing of the left foot of the motion the dataset holds.
  TwoTables t;
  t.opt.window_start = prepare::WindowStart::left_foot_strike;
  std::vector<prepare::ClipReport> report;
  const auto ds = prepare::prepare_bvh_corpus(t.opt, report);
  int32_t walk = -1;
  for (size_t c = 0; c < ds.clips.size(); ++c)
    if (ds.clips[c].name == "humanoid3d_long_walk1") walk = int32_t(c);
  ASSERT_GE(walk, 0);
  const auto m = data::clip_motion(ds, walk, 0, ds.clips[size_t(walk)].frames);
  const auto strikes = body::foot_strikes(body::forward_kinematics(m.rots, m.trans), body::kLeftFoot, ds.fps);
  ASSERT_GE(strikes.size(), 4u);
  for (size_t k = 1; k < strikes.size(); ++k) {  // a stride: about a second
    EXPECT_GE(strikes[k] - strikes[k - 1], 20) << "strike " << k;
    EXPECT_LE(strikes[k] - strikes[k - 1], 50) << "strike " << k;
  }
  auto is_strike = [&](int64_t f) { return std::binary_search(strikes.begin(), strikes.end(), f); };
  int pairs = 0;
  for (const auto& p : ds.pairs) {
    if (p.clip != walk) continue;
    ++pairs;
    EXPECT_TRUE(is_strike(p.a_begin)) << p.a_begin;
    EXPECT_TRUE(is_strike(p.t_begin)) << p.t_begin;
    EXPECT_TRUE(is_strike(p.b_end) || p.b_end == ds.clips[size_t(walk)].frames) << p.b_end;
  }
  EXPECT_GE(pairs, 2);
  // The run (25 frames) still has no pair, as without anchors; nothing else changes.
  for (const auto& p : ds.pairs) EXPECT_NE(ds.clips[size_t(p.clip)].text, "run");
}

TEST(Prepare, FrameLevelLabelsGivePairsOfDifferentActions) {
  // A real clip (Start Walk Stop, 131_01) with a segment table of our own: stand, walk, a short
  // turn, walk, stand. Its pairs follow the labels; mirrored, the turn turns the other way.
  test::TempDir dir;
  const auto mocap = test::shared_path("data/mocap");
  const std::string file = (mocap / "bvh/cmu_cgspeed_max/131_01.bvh").string();
  std::ofstream(dir / "labels.tsv") << "file\trig\ttext\n" << file << "\tcmu_max\tStart Walk Stop\n";
  const std::string clip = prepare::clip_name_of(file);
  std::vector<prepare::CorpusSegment> table = {
      {clip, file, 0, 40, "stand", prepare::LabelSource::segmenter},
      {clip, file, 40, 130, "walk", prepare::LabelSource::segmenter},
      {clip, file, 130, 145, "turn left while walking", prepare::LabelSource::segmenter},
      {clip, file, 145, 200, "walk", prepare::LabelSource::segmenter},
      {clip, file, 200, 248, "stand", prepare::LabelSource::segmenter}};
  prepare::write_segment_table(dir / "segments.tsv", table);
  test::write_text(dir / "para.tsv", "label\tparaphrase\tuse\nstand\tstand still\ttrain\nwalk\tstroll\theldout\n");
  prepare::BvhCorpusOptions opt;
  opt.labels = {dir / "labels.tsv"};
  opt.rigs_dir = test::source_path("data/rigs");
  opt.segments = dir / "segments.tsv";
  opt.paraphrases = dir / "para.tsv";
  opt.mirror = true;
  opt.val_percent = 0;
  std::vector<prepare::ClipReport> report;
  const auto ds = prepare::prepare_bvh_corpus(opt, report);
  ASSERT_EQ(ds.clips.size(), 2u);
  ASSERT_TRUE(report[0].kept) << report[0].reason;
  const int64_t first = report[0].tpose_frames;
  // Segments: the labels, the turn widened to 45 frames with its lead-in and settle.
  std::vector<std::string> texts;
  for (const auto& s : ds.segments)
    if (s.clip == 0) texts.push_back(s.text);
  EXPECT_EQ(texts, (std::vector<std::string>{"stand", "walk", "turn left while walking", "walk", "stand"}));
  for (const auto& s : ds.segments)
    if (s.clip == 0 && s.text == "turn left while walking") {
      EXPECT_EQ(s.end - s.begin, 45);  // widened
      EXPECT_EQ(s.begin, 130 - 15 - first);
    }
  for (const auto& s : ds.segments)
    if (s.clip == 1 && s.begin == ds.segments[2].begin) {
      EXPECT_EQ(s.text, "turn right while walking");
    }
  // Pairs of different actions in both orders of every boundary, each side 15..90 frames.
  std::set<std::pair<std::string, std::string>> changes;
  int windows = 0;
  for (const auto& p : ds.pairs) {
    EXPECT_GE(p.t_begin - p.a_begin, 15);
    EXPECT_LE(p.t_begin - p.a_begin, 90);
    EXPECT_LE(p.b_end - p.t_begin, 90);
    if (p.source == data::PairSource::action_change) {
      if (p.clip == 0) changes.insert({p.text_a, p.text_b});
      EXPECT_NE(p.text_a, p.text_b);
    } else {
      ++windows;
      EXPECT_EQ(p.text_a, p.text_b);
    }
  }
  EXPECT_EQ(changes, (std::set<std::pair<std::string, std::string>>{{"stand", "walk"},
                                                                    {"walk", "turn left while walking"},
                                                                    {"turn left while walking", "walk"},
                                                                    {"walk", "stand"}}));
  EXPECT_GT(windows, 0);
  // Weights: standing at most 15 % of the draws, every other primitive at least 3 %.
  std::map<std::string, double> share;
  double total = 0;
  for (const auto& p : ds.pairs)
    share[std::string(prepare::to_string(prepare::primitive_of(p.text_b)))] += p.weight, total += p.weight;
  EXPECT_LE(share["stand"] / total, 0.15 + 1e-9);
  EXPECT_GE(share["turn"] / total, 0.03 - 1e-9);
  EXPECT_TRUE(ds.meta.contains("balance"));
  // The training paraphrases of trained labels only; the held-out one never.
  EXPECT_EQ(ds.meta["paraphrases"], (nlohmann::json{{"stand", {"stand still"}}}));
  // A clip the table does not list keeps its text and window pairs.
  std::ofstream(dir / "labels2.tsv") << "file\trig\ttext\n"
                                     << (mocap / "bvh/deepmimic/humanoid3d_walk.bvh").string()
                                     << "\tdeepmimic_humanoid3d\twalk\n";
  opt.labels = {dir / "labels2.tsv"};
  report.clear();
  const auto plain = prepare::prepare_bvh_corpus(opt, report);
  for (const auto& p : plain.pairs) EXPECT_EQ(p.source, data::PairSource::window);
}
