// Sessions (generate/session.h): what the appends return, concatenated, is generate() of the
// whole list bit for bit (TEACH and Independent, 1-8 actions, with and without Slerp, alignment
// and grounding); returned frames never change; Joint refuses; limits; one generator under
// several threads' sessions.
#include <gtest/gtest.h>

#include <memory>
#include <thread>

#include "errors.h"
#include "model_fixture.h"
#include "teach/core/error.h"
#include "teach/generate/generator.h"
#include "teach/generate/session.h"
#include "test_util.h"
#include "word_hash_encoder.h"

using namespace teach;
using teach::Action;

namespace {

std::shared_ptr<const generate::Generator> tiny(const test::TempDir& dir, Method method) {
  const auto p = dir / (std::string(to_string(method)) + ".safetensors");
  test::write_random_model(p, test::tiny_config(method, test::WordHashEncoder::kDim), method,
                           test::WordHashEncoder().id(), 5);
  return std::make_shared<const generate::Generator>(p, std::make_shared<test::WordHashEncoder>());
}

const std::vector<Action> kActions = {
    {"walk forward", 45},        {"turn around", 10}, {"jump", 33},     {"stand still", 61},
    {"wave the right hand", 16}, {"kick", 40},        {"sit down", 12}, {"run", 75}};

// m's frames [from, from + part.frames) equal part's, exactly.
void expect_same_frames(const Motion& m, int64_t from, const Motion& part, const std::string& what) {
  ASSERT_LE(from + part.frames, m.frames) << what;
  for (int64_t t = 0; t < part.frames; ++t) {
    for (int k = 0; k < 22 * 9; ++k)
      ASSERT_EQ(m.rots[size_t((from + t) * 22 * 9 + k)], part.rots[size_t(t * 22 * 9 + k)])
          << what << " frame " << from + t;
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(m.transl[size_t((from + t) * 3 + k)], part.transl[size_t(t * 3 + k)]) << what << " frame " << from + t;
    for (int k = 0; k < 22 * 3; ++k)
      ASSERT_EQ(m.joints[size_t((from + t) * 66 + k)], part.joints[size_t(t * 66 + k)])
          << what << " frame " << from + t;
  }
}

}  // namespace

TEST(Session, AppendsConcatenateToGenerateBitForBit) {
  test::TempDir dir;
  struct Setting {
    int64_t W;
    Align align;
    bool ground;
  };
  const std::vector<Setting> settings = {
      {8, Align::full, true}, {8, Align::full, false}, {0, Align::none, true}, {4, Align::translation, true}};
  for (Method method : {Method::teach, Method::independent}) {
    const auto gen = tiny(dir, method);
    for (const auto& s : settings)
      for (size_t K = 1; K <= kActions.size(); ++K) {
        generate::GenerateOptions opt;
        opt.slerp_window = s.W, opt.align = s.align, opt.ground = s.ground, opt.seed = 40 + K, opt.threads = 1;
        const std::vector<Action> actions(kActions.begin(), kActions.begin() + int64_t(K));
        const auto whole = gen->generate(actions, opt);
        generate::Session session(gen, opt);
        const std::string what = std::string(to_string(method)) + " K " + std::to_string(K) + " W " +
                                 std::to_string(s.W) + (s.ground ? " grounded" : "");
        int64_t returned = 0;
        for (const auto& a : actions) {
          const auto part = session.append(a);
          expect_same_frames(whole, returned, part, what);
          returned += part.frames;
          // Everything decoded is returned but grounding's look-ahead and the rest of a chunk.
          const int64_t decoded = session.frames() + session.pending_frames();
          EXPECT_LE(session.pending_frames(), session.held_back()) << what;
          if (s.ground && decoded >= 69) {
            EXPECT_GE(session.pending_frames(), 60) << what;
          }
          if (!s.ground) {
            EXPECT_EQ(session.pending_frames(), 0) << what;
          }
          EXPECT_EQ(session.frames(), returned) << what;
        }
        const auto rest = session.finish();
        expect_same_frames(whole, returned, rest, what);
        returned += rest.frames;
        EXPECT_EQ(returned, whole.frames) << what;
        // Finality: motion() is what was returned, and equals generate().
        const auto all = session.motion();
        ASSERT_EQ(all.frames, whole.frames) << what;
        expect_same_frames(whole, 0, all, what);
        EXPECT_EQ(all.texts, whole.texts) << what;
        EXPECT_EQ(all.lengths, whole.lengths) << what;
      }
  }
}

TEST(Session, ReturnsThePartsOfTheActionsItsFramesBelongTo) {
  test::TempDir dir;
  const auto gen = tiny(dir, Method::teach);
  generate::GenerateOptions opt;
  generate::Session s(gen, opt);
  EXPECT_EQ(s.held_back(), 69);  // 60 ahead, in chunks of 10
  const auto a = s.append({"walk", 95});
  EXPECT_EQ(a.frames, 30);  // the whole chunks with 60 frames after them
  EXPECT_EQ(a.texts, std::vector<std::string>{"walk"});
  const auto b = s.append({"jump", 50});
  EXPECT_EQ(b.frames, 50);  // frames 30-79, all of the walk
  EXPECT_EQ(b.texts, std::vector<std::string>{"walk"});
  EXPECT_EQ(s.pending_frames(), 65);
  const auto c = s.append({"kick", 40});
  EXPECT_EQ(c.frames, 40);  // frames 80-119: the walk's last 15, the jump's first 25
  EXPECT_EQ(c.texts, (std::vector<std::string>{"walk", "jump"}));
  EXPECT_EQ(c.lengths, (std::vector<int64_t>{15, 25}));
  // A short action may return nothing yet.
  generate::Session t(gen, opt);
  EXPECT_EQ(t.append({"walk", 12}).frames, 0);
  EXPECT_EQ(t.finish().frames, 12);
  // Without grounding nothing is held back.
  opt.ground = false;
  generate::Session u(gen, opt);
  EXPECT_EQ(u.held_back(), 0);
  EXPECT_EQ(u.append({"walk", 12}).frames, 12);
}

TEST(Session, RefusesJointLimitsAndFinishedSessions) {
  test::TempDir dir;
  const auto joint = tiny(dir, Method::joint);
  test::expect_error_with([&] { generate::Session(joint, {}); },
                          "session: a joint model decodes all its actions in one pass");
  const auto gen = tiny(dir, Method::teach);
  generate::SessionLimits lim;
  lim.max_actions = 2, lim.max_frames = 100;
  generate::Session s(gen, {}, lim);
  s.append({"walk", 40});
  test::expect_error_with([&] { s.append({"run", 61}); }, "session: at most 100 frames (3 s) in one session");
  s.append({"run", 60});
  test::expect_error_with([&] { s.append({"run", 20}); }, "session: at most 2 actions in one session");
  test::expect_error_with([&] { s.append({" ", 20}); }, "session: at most 2 actions");
  generate::Session v(gen, {});
  v.append({"walk", 40});
  test::expect_error_with([&] { v.append({"", 20}); }, "generate: action 2 has an empty text");
  test::expect_error_with([&] { v.append({"walk", 5}); }, "generate: action 2 (\"walk\") lasts 5 frames");
  test::expect_error_with([&] { generate::Session(gen, {}).finish(); }, "session: no actions to finish");
  v.finish();
  test::expect_error_with([&] { v.append({"walk", 40}); }, "session: it is finished");
  // reset() starts the same motion again (same seed).
  v.reset();
  v.append({"walk", 40});
  v.finish();
  generate::Session w(gen, {});
  w.append({"walk", 40});
  w.finish();
  EXPECT_EQ(v.motion().transl, w.motion().transl);
}

TEST(Session, OneGeneratorServesSessionsOnSeveralThreads) {
  test::TempDir dir;
  const auto gen = tiny(dir, Method::teach);
  std::vector<Motion> got(4), want(4);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < got.size(); ++i)
    threads.emplace_back([&, i] {
      generate::GenerateOptions opt;
      opt.seed = i, opt.threads = 1;
      const std::vector<Action> actions(kActions.begin(), kActions.begin() + 3 + int64_t(i));
      generate::Session s(gen, opt);
      for (const auto& a : actions) s.append(a);
      s.finish();
      got[i] = s.motion();
      want[i] = gen->generate(actions, opt);
    });
  for (auto& t : threads) t.join();
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].transl, want[i].transl) << i;
    EXPECT_EQ(got[i].rots, want[i].rots) << i;
  }
}
