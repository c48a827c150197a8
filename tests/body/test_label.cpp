// teach label (prepare/label.h, prepare/label_corpus.h): the segmenter on hand-made joint
// motions whose every action is known by construction, the merge rule, the segment table, human
// labels and their agreement, event widening and pairs of different actions in teach prepare.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "errors.h"
#include "joint_builder.h"
#include "teach/body/fk.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/prepare/label.h"
#include "teach/prepare/label_corpus.h"
#include "teach/prepare/prepare.h"
#include "test_util.h"

using namespace teach;
using namespace teach::prepare;

namespace {

constexpr double kFps = test::kBuilderFps;
using test::Builder;
using test::standing_body;
using test::with;

std::vector<LabelSegment> segments_of(const Builder& b) { return segment_motion(b.joints, kFps); }

// The label over frame t.
std::string label_at(const std::vector<LabelSegment>& segs, int64_t t) {
  for (const auto& s : segs)
    if (t >= s.begin && t < s.end) return s.label;
  return "";
}

void expect_tiles(const std::vector<LabelSegment>& segs, int64_t frames) {
  ASSERT_FALSE(segs.empty());
  EXPECT_EQ(segs.front().begin, 0);
  EXPECT_EQ(segs.back().end, frames);
  for (size_t i = 1; i < segs.size(); ++i) {
    EXPECT_EQ(segs[i].begin, segs[i - 1].end);
    EXPECT_NE(segs[i].label, segs[i - 1].label);
  }
}

}  // namespace

TEST(Label, StandWalkTurnAroundStand) {
  const auto pose = standing_body();
  Builder b;
  b.stand(2, pose);
  b.travel(3, 1.2, 0, pose);
  b.stand(0.5, pose);
  b.turn(1.2, 180, pose);
  b.stand(2, pose);
  const auto segs = segments_of(b);
  const int64_t T = int64_t(b.joints.size() / 22);
  expect_tiles(segs, T);
  EXPECT_EQ(label_at(segs, 30), "stand");
  EXPECT_EQ(label_at(segs, 60 + 45), "walk");
  EXPECT_EQ(label_at(segs, 60 + 90 + 15 + 18), "turn around in place");
  EXPECT_EQ(label_at(segs, T - 10), "stand");
  // The walk's segment starts within the smoothing of where it does.
  for (const auto& s : segs)
    if (s.label == "walk") {
      EXPECT_NEAR(double(s.begin), 60, 8);
    }
}

TEST(Label, RunBackwardsSidestepAndTurnsWhileWalking) {
  const auto pose = standing_body();
  Builder b;
  b.travel(2, 3.0, 0, pose);    // run
  b.travel(2, 1.0, 180, pose);  // walk backwards
  b.travel(2, 1.0, 90, pose);   // sidestep to the left
  b.travel(2, 1.0, 0, pose);
  b.heading += 0;
  {
    // A left turn of 90 degrees while walking on.
    const int n = 30;
    for (int i = 0; i < n; ++i) {
      b.heading += 90.0 / n;
      const Vec3 f = b.forward();
      b.at = b.at + (1.0 / kFps) * f;
      b.frame(pose);
    }
  }
  b.travel(2, 1.0, 0, pose);
  const auto segs = segments_of(b);
  expect_tiles(segs, int64_t(b.joints.size() / 22));
  EXPECT_EQ(label_at(segs, 30), "run");
  EXPECT_EQ(label_at(segs, 90), "walk backwards");
  EXPECT_EQ(label_at(segs, 150), "sidestep left");
  EXPECT_EQ(label_at(segs, 210), "walk");
  EXPECT_EQ(label_at(segs, 255), "turn left while walking");
  EXPECT_EQ(label_at(segs, 300), "walk");
}

TEST(Label, JumpSquatKickArmsAndWave) {
  const auto pose = standing_body();
  Builder b;
  b.stand(1, pose);
  b.jump(0.5, 0.3, pose);  // frames 30-44
  b.stand(1, pose);
  // Squat: everything above the knees 0.35 m lower for a second (feet stay down).
  const auto squat = with(pose, [](auto& p) {
    for (int j = 0; j < 22; ++j)
      if (j != body::kLeftAnkle && j != body::kRightAnkle && j != body::kLeftFoot && j != body::kRightFoot &&
          j != body::kLeftKnee && j != body::kRightKnee)
        p[size_t(j)].z -= 0.35;
  });
  b.stand(1, squat);  // frames 75-104
  b.stand(1, pose);
  // Kick: the right leg stretched forward and up, the ankle above the knee.
  const auto kick = with(
      pose, [](auto& p) { p[body::kRightKnee].z = 0.55, p[body::kRightAnkle].z = 0.7, p[body::kRightFoot].z = 0.72; });
  b.stand(0.4, kick);  // frames 135-146
  b.stand(1, pose);
  // A knee raise: the foot as high, but the shin hangs down from a high knee: no kick.
  const auto knee = with(
      pose, [](auto& p) { p[body::kRightKnee].z = 0.95, p[body::kRightAnkle].z = 0.5, p[body::kRightFoot].z = 0.45; });
  b.stand(0.4, knee);  // frames 177-188
  b.stand(1, pose);
  const auto arms = with(pose, [](auto& p) {
    p[body::kLeftWrist].z = p[body::kHead].z + 0.2, p[body::kRightWrist].z = p[body::kHead].z + 0.2;
  });
  b.stand(1, arms);  // frames 219-248
  b.stand(1, pose);
  // Wave: the right wrist over its shoulder swinging sideways, 2 Hz, 15 cm either side.
  for (int i = 0; i < 60; ++i) {  // frames 279-338
    auto p = pose;
    const double s = 0.15 * std::sin(2 * kPi * 2.0 * i / kFps);
    p[body::kRightWrist] = p[body::kRightShoulder] + Vec3{s, 0, 0.25};
    b.frame(p);
  }
  b.stand(1, pose);
  const auto segs = segments_of(b);
  expect_tiles(segs, int64_t(b.joints.size() / 22));
  EXPECT_EQ(label_at(segs, 37), "jump");
  EXPECT_EQ(label_at(segs, 90), "squat");
  EXPECT_EQ(label_at(segs, 140), "kick");
  EXPECT_NE(label_at(segs, 182), "kick");
  EXPECT_EQ(label_at(segs, 234), "raise both arms");
  EXPECT_EQ(label_at(segs, 310), "wave the right hand");
  EXPECT_EQ(label_at(segs, 5), "stand");
  EXPECT_EQ(label_at(segs, int64_t(b.joints.size() / 22) - 5), "stand");
}

TEST(Label, ForwardJumpAndRefusals) {
  const auto pose = standing_body();
  Builder b;
  b.stand(1, pose);
  const int n = 15;
  for (int i = 0; i < n; ++i) {
    b.at = b.at + (0.06) * b.forward();
    auto p = pose;
    const double u = (i + 0.5) / n;
    for (auto& q : p) q.z += 4 * 0.3 * u * (1 - u);
    b.frame(p);
  }
  b.stand(1, pose);
  EXPECT_EQ(label_at(segments_of(b), 37), "jump forward");
  test::expect_error_with([] { segment_motion(std::vector<Vec3>(21), kFps); }, "frames x 22");
  test::expect_error_with([] { segment_motion(std::vector<Vec3>(22), kFps); }, "at least 2 frames");
  test::expect_error_with([] { segment_motion(std::vector<Vec3>(44), 0); }, "fps must be positive");
}

TEST(Label, ClipTextsAndTheMergeRule) {
  for (const char* actions :
       {"walk", "walk, 90-degree left turn", "Start Walk Stop", "run/jog, sudden stop", "stand idle",
        "jump up and down, hop on one foot", "navigate - walk forward, backward, sideways",
        "playground - forward jumps, turn around", "forward jump"})
    EXPECT_EQ(classify_clip_text(actions), ClipTextKind::actions) << actions;
  for (const char* specific : {"zombie walk", "martial arts walk: karate kata bassai", "dance", "jumping jacks",
                               "walk on uneven terrain", "basketball - forward dribble", "wave hello", ""})
    EXPECT_EQ(classify_clip_text(specific), ClipTextKind::specific) << specific;
  const std::vector<LabelSegment> segs = {{0, 40, Primitive::stand, "stand"},
                                          {40, 50, Primitive::transition, "transition"},
                                          {50, 150, Primitive::walk, "walk"},
                                          {150, 170, Primitive::turn, "turn left while walking"},
                                          {170, 200, Primitive::stand, "stand"}};
  // A list of actions keeps the segmenter's labels.
  const auto a = merge_with_clip_text(segs, 200, "walk, 90-degree left turn", kFps);
  ASSERT_EQ(a.size(), 5u);
  EXPECT_EQ(a[3].label, "turn left while walking");
  EXPECT_EQ(a[3].source, LabelSource::segmenter);
  // A specific text: the leading second of standing (and its transition) stays, the trailing
  // 30 frames are a second too; the rest is the text.
  const auto m = merge_with_clip_text(segs, 200, "zombie walk", kFps);
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[0].label, "stand");
  EXPECT_EQ(m[1].label, "transition");
  EXPECT_EQ(m[2].label, "zombie walk");
  EXPECT_EQ(m[2].source, LabelSource::clip_text);
  EXPECT_EQ(m[2].begin, 50);
  EXPECT_EQ(m[2].end, 170);
  EXPECT_EQ(m[3].label, "stand");
  // Standing shorter than a second is part of the action.
  const auto s = merge_with_clip_text({{0, 20, Primitive::stand, "stand"}, {20, 100, Primitive::walk, "walk"}}, 100,
                                      "dance", kFps);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].label, "dance");
  test::expect_error_with([&] { merge_with_clip_text(segs, 210, "walk", kFps); }, "do not tile");
  EXPECT_EQ(primitive_of("turn right while running"), Primitive::turn);
  EXPECT_EQ(primitive_of("Turn Left"), Primitive::turn);
  EXPECT_EQ(primitive_of("turn around in place"), Primitive::turn_around);
  EXPECT_EQ(primitive_of("walk forward"), Primitive::walk);
  EXPECT_EQ(primitive_of("zombie walk"), Primitive::other);
  EXPECT_EQ(primitive_of("jumping jacks"), Primitive::other);
  EXPECT_EQ(primitive_of("Stand"), Primitive::stand);
}

TEST(Label, WidenEventsTakesLeadInAndSettle) {
  // A 20-frame turn between walks becomes 45 frames: 12 before, 13 after.
  auto r = widen_events({{0, 60, "walk"}, {60, 80, "turn left while walking"}, {80, 140, "walk"}}, 45);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[1], (LabelledRange{48, 93, "turn left while walking"}));
  EXPECT_EQ(r[0].end, 48);
  EXPECT_EQ(r[2].begin, 93);
  // At the clip's start all of it comes from after; a neighbour keeps one frame.
  r = widen_events({{0, 10, "jump"}, {10, 20, "stand"}}, 45);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0], (LabelledRange{0, 19, "jump"}));
  EXPECT_EQ(r[1], (LabelledRange{19, 20, "stand"}));
  // Long events and other labels are left alone.
  const std::vector<LabelledRange> same = {{0, 50, "stand"}, {50, 100, "kick"}, {100, 120, "dance"}};
  EXPECT_EQ(widen_events(same, 45), same);
}

TEST(Label, SegmentTableAndHumanLabels) {
  test::TempDir dir;
  const std::vector<CorpusSegment> segs = {{"a/x", "bvh/a/x.bvh", 0, 30, "stand", LabelSource::segmenter},
                                           {"a/x", "bvh/a/x.bvh", 30, 90, "zombie walk", LabelSource::clip_text},
                                           {"b/y", "bvh/b/y.bvh", 0, 10, "squat", LabelSource::human}};
  write_segment_table(dir / "s.tsv", segs);
  EXPECT_EQ(read_segment_table(dir / "s.tsv"), segs);
  test::write_text(dir / "bad.tsv", "clip\tstart\tend\tlabel\tsource\na\t5\t3\twalk\tsegmenter\n");
  test::expect_error_with([&] { read_segment_table(dir / "bad.tsv"); }, "end must be after start");
  test::write_text(dir / "bad2.tsv", "clip\tstart\tend\tlabel\tsource\na\t0\t3\twalk\trobot\n");
  test::expect_error_with([&] { read_segment_table(dir / "bad2.tsv"); }, "source must be");
  test::write_text(dir / "bad3.tsv",
                   "clip\tstart\tend\tlabel\tsource\na\t0\t30\twalk\tsegmenter\na\t20\t40\tstand\tsegmenter\n");
  test::expect_error_with([&] { read_segment_table(dir / "bad3.tsv"); }, "overlaps");
  // BABEL's form: frame rows, and a seq row for a clip without frame rows.
  test::write_text(dir / "h.tsv",
                   "bvh_file\tlevel\tstart_frame\tend_frame\tproc_label\n"
                   "bvh/c/1.bvh\tframe\t0\t120\tstand\nbvh/c/1.bvh\tframe\t120\t480\twalk\n"
                   "bvh/c/1.bvh\tseq\t\t\tdance\nbvh/c/2.bvh\tseq\t\t\trun\n");
  const auto h = read_human_labels(dir / "h.tsv");
  ASSERT_EQ(h.size(), 2u);
  ASSERT_EQ(h.at("c/1").size(), 2u);
  EXPECT_EQ(h.at("c/1")[1].label, "walk");
  EXPECT_EQ(h.at("c/2")[0].end_frame, -1);
  test::write_text(dir / "h2.tsv", "file\tstart_frame\tend_frame\ttext\nbvh/c/1.bvh\t10\tx\twalk\n");
  test::expect_error_with([&] { read_human_labels(dir / "h2.tsv"); }, "not a frame number");
}

TEST(Label, CorpusAgreementAndHumanReplacement) {
  // Two real clips: a walk that stops (Start Walk Stop) and a standing clip; human labels for the
  // first (a table of our own in mocap6's form), BABEL's form for the second.
  test::TempDir dir;
  const auto mocap = test::shared_path("data/mocap");
  test::write_text(dir / "labels.tsv", "file\trig\ttext\n" + (mocap / "bvh/cmu_cgspeed_max/131_01.bvh").string() +
                                           "\tcmu_max\tStart Walk Stop\n" +
                                           (mocap / "bvh/deepmimic/humanoid3d_walk.bvh").string() +
                                           "\tdeepmimic_humanoid3d\twalk\n");
  const std::string clip1 = clip_name_of((mocap / "bvh/cmu_cgspeed_max/131_01.bvh").string());
  const std::string clip2 = clip_name_of((mocap / "bvh/deepmimic/humanoid3d_walk.bvh").string());
  // 131_01 is at 120 fps: frames 0-600 of the file are 0-150 at 30 fps.
  test::write_text(dir / "human.tsv", "file\tstart_frame\tend_frame\ttext\n" +
                                          (mocap / "bvh/cmu_cgspeed_max/131_01.bvh").string() + "\t0\t600\twalk\n");
  test::write_text(dir / "check.tsv", "bvh_file\tlevel\tstart_frame\tend_frame\tproc_label\n" +
                                          (mocap / "bvh/deepmimic/humanoid3d_walk.bvh").string() + "\tseq\t\t\twalk\n");
  LabelCorpusOptions opt;
  opt.corpus.labels = {dir / "labels.tsv"};
  opt.corpus.rigs_dir = test::source_path("data/rigs");
  opt.human = {dir / "human.tsv"};
  opt.checks = {dir / "check.tsv"};
  const auto res = label_corpus(opt);
  ASSERT_EQ(res.report.size(), 2u);
  // The human clip: its label from frame (T-pose trimmed) to 150, transition after.
  std::vector<CorpusSegment> one, two;
  for (const auto& s : res.segments) (s.clip == clip1 ? one : two).push_back(s);
  ASSERT_FALSE(one.empty());
  EXPECT_EQ(one.front().label, "walk");
  EXPECT_EQ(one.front().source, LabelSource::human);
  EXPECT_EQ(one.front().end, 150);
  for (size_t i = 1; i < one.size(); ++i) EXPECT_EQ(one[i].label, "transition");
  // The other keeps the segmenter's labels; a DeepMimic walk is all walking.
  ASSERT_FALSE(two.empty());
  int64_t walk = 0, total = 0;
  for (const auto& s : two) {
    EXPECT_EQ(s.source, LabelSource::segmenter);
    total += s.end - s.begin;
    if (s.label == "walk") walk += s.end - s.begin;
  }
  EXPECT_GT(walk, total * 8 / 10);
  // Agreement with the check: every frame is human "walk"; ours mostly agree.
  const auto& a = res.agreement.at((dir / "check.tsv").string());
  EXPECT_EQ(a.clips, 1);
  EXPECT_EQ(a.human_frames.at(Primitive::walk), total);
  EXPECT_EQ(a.frames.at({Primitive::walk, Primitive::walk}), walk);
  const std::string md = agreement_markdown(a);
  EXPECT_NE(md.find("| walk |"), std::string::npos);
  // Summaries are there for every kept clip.
  EXPECT_EQ(res.signals.size(), 2u);
}
