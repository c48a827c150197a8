// Generation (DEFINITIONS §6): alignment and Slerp at the boundaries on hand-made motions, and the
// Generator's contract on tiny models with random weights for every method (frames, seeds,
// the mean, TEACH's conditioning on the past, fixed noise, validation errors); the prompt
// readers.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <memory>
#include <thread>

#include "arrays.h"
#include "model_fixture.h"
#include "teach/body/fk.h"
#include "teach/body/motion.h"
#include "teach/core/error.h"
#include "teach/features/rfeats.h"
#include "teach/generate/generator.h"
#include "teach/geometry/rotation.h"
#include "teach/geometry/slerp.h"
#include "teach/infer/teach_net.h"
#include "test_util.h"
#include "word_hash_encoder.h"

using namespace teach;
using body::kNumJoints;
using teach::Action;

namespace {

// A walking, standing body in the Z-up world: frames [begin, begin + T) of m, heading `yaw`,
// moving along its x.
void walker(body::Motion& m, int64_t begin, int64_t T, double yaw, double speed) {
  const Mat3 stand = geometry::axis_angle_to_matrix({M_PI / 2, 0.0, 0.0});
  const Mat3 turn = geometry::rotation_z(yaw);
  for (int64_t t = 0; t < T; ++t) {
    for (int j = 0; j < kNumJoints; ++j) m.rots[size_t((begin + t) * kNumJoints + j)] = Mat3::identity();
    m.rots[size_t((begin + t) * kNumJoints)] = turn * stand;
    m.trans[size_t(begin + t)] = {double(t) * speed + 5.0, -2.0, 0.9};
  }
}

body::Motion blank(int64_t T) {
  body::Motion m;
  m.rots.assign(size_t(T * kNumJoints), Mat3::identity());
  m.trans.assign(size_t(T), Vec3{});
  return m;
}

Mat3& root(body::Motion& m, int64_t t) { return m.rots[size_t(t * kNumJoints)]; }

// The ground-plane speeds |xy[t] - xy[t-1]| of frames [begin, begin + n).
std::vector<double> speeds(const body::Motion& m, int64_t begin, int64_t n) {
  std::vector<double> s;
  for (int64_t t = begin + 1; t < begin + n; ++t)
    s.push_back(
        std::hypot(m.trans[size_t(t)].x - m.trans[size_t(t - 1)].x, m.trans[size_t(t)].y - m.trans[size_t(t - 1)].y));
  return s;
}

std::vector<double> xy_velocities(const body::Motion& m, int64_t begin, int64_t n) {
  std::vector<double> v;
  for (int64_t t = begin + 1; t < begin + n; ++t)
    v.insert(v.end(),
             {m.trans[size_t(t)].x - m.trans[size_t(t - 1)].x, m.trans[size_t(t)].y - m.trans[size_t(t - 1)].y});
  return v;
}

double mat_diff(const Mat3& a, const Mat3& b) { return test::max_abs_diff(a.m, b.m); }
double vec_diff(const Vec3& a, const Vec3& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

// A tiny TEACH or TEMOS model with random weights, in a file of its own, and its generator over
// the word-hash text encoder.
struct TinyModel {
  explicit TinyModel(Method method, uint64_t seed = 3)
      : path(write(dir, method, seed)), gen(path, std::make_shared<test::WordHashEncoder>()) {}
  static std::filesystem::path write(const test::TempDir& d, Method method, uint64_t seed) {
    const auto p = d / "tiny.safetensors";
    test::write_random_model(p, test::tiny_config(method, test::WordHashEncoder::kDim), method,
                             test::WordHashEncoder().id(), seed);
    return p;
  }
  test::TempDir dir;
  std::filesystem::path path;
  generate::Generator gen;
};

double max_diff(const std::vector<float>& a, const std::vector<float>& b) { return test::max_abs_diff(a, b); }

}  // namespace

TEST(AlignSlerp, FullAlignmentJoinsHeadingAndPosition) {
  // Two actions of 30 frames: the second faces elsewhere and starts far away.
  const int64_t T = 60, W = 8;
  auto m = blank(T);
  walker(m, 0, 30, 0.0, 0.02);
  walker(m, 30, 30, 1.3, 0.03);
  for (int64_t t = 30; t < 60; ++t) m.trans[size_t(t)].x += 40.0;
  const Mat3 original_first = root(m, 30 + W);
  const auto second_speeds = speeds(m, 30 + W, 30 - W);
  const body::Motion before = m;
  generate::GenerateOptions opt;
  opt.slerp_window = W;
  generate::align_and_slerp(m, {30, 30}, opt);
  ASSERT_EQ(m.frames(), T);
  ASSERT_EQ(m.rots.size(), size_t(T * kNumJoints));
  // The first action is untouched.
  for (int64_t t = 0; t < 30; ++t) {
    EXPECT_EQ(m.trans[size_t(t)], before.trans[size_t(t)]) << t;
    for (int j = 0; j < kNumJoints; ++j)
      EXPECT_EQ(m.rots[size_t(t * kNumJoints + j)], before.rots[size_t(t * kNumJoints + j)]);
  }
  // The aligned action starts exactly at the previous last frame's ground position, height kept.
  EXPECT_NEAR(m.trans[30 + W].x, m.trans[29].x, 1e-12);
  EXPECT_NEAR(m.trans[30 + W].y, m.trans[29].y, 1e-12);
  EXPECT_NEAR(m.trans[40].z, 0.9, 1e-12);
  // Its root was turned by R = Rz(aa_z(first) - aa_z(previous last)), G0 <- R^T G0 (the
  // released approximation of the heading difference: the axis-angle z of a standing body is
  // not its yaw, so the true facing still differs by some degrees).
  const double offset = geometry::axis_angle_heading(original_first) - geometry::axis_angle_heading(root(m, 29));
  const Mat3 R = geometry::rotation_z(offset);
  EXPECT_LE(mat_diff(root(m, 30 + W), R.transpose() * original_first), 1e-12);
  for (int64_t t = 30 + W; t < T; ++t) {
    EXPECT_LE(mat_diff(root(m, t), R.transpose() * before.rots[size_t(t * kNumJoints)]), 1e-12) << t;
    // The body's local rotations are not turned.
    for (int j = 1; j < kNumJoints; ++j)
      EXPECT_EQ(m.rots[size_t(t * kNumJoints + j)], before.rots[size_t(t * kNumJoints + j)]);
  }
  // Its velocities were turned, not scaled: same speeds.
  const auto vel_speeds = speeds(m, 30 + W, 30 - W);
  EXPECT_ALL_NEAR(vel_speeds, second_speeds, 1e-12);
  // The gap is the Slerp of its two ends with weights linspace(0,1,W+2)[1:-1]; translation lerped.
  const auto w = geometry::slerp_weights(int(W));
  ASSERT_EQ(w.size(), size_t(W));
  for (int64_t k = 0; k < W; ++k) EXPECT_NEAR(w[size_t(k)], double(k + 1) / double(W + 1), 1e-15);
  for (int64_t k = 0; k < W; ++k) {
    const double a = w[size_t(k)];
    for (int j = 0; j < kNumJoints; ++j) {
      const auto q0 = geometry::matrix_to_quaternion(m.rots[size_t(29 * kNumJoints + j)]);
      const auto q1 = geometry::matrix_to_quaternion(m.rots[size_t((30 + W) * kNumJoints + j)]);
      const Mat3 expect = geometry::quaternion_to_matrix(geometry::slerp(q0, q1, a));
      EXPECT_LE(mat_diff(m.rots[size_t((30 + k) * kNumJoints + j)], expect), 1e-12) << k << " " << j;
    }
    EXPECT_LE(vec_diff(m.trans[size_t(30 + k)], (1 - a) * m.trans[29] + a * m.trans[30 + W]), 1e-12) << k;
  }
}

TEST(AlignSlerp, TranslationOnlyAndNone) {
  const int64_t T = 40;
  auto m = blank(T);
  walker(m, 0, 20, 0.0, 0.02);
  walker(m, 20, 20, 1.0, 0.02);
  const body::Motion m0 = m;
  generate::GenerateOptions opt;
  opt.slerp_window = 0;
  opt.align = Align::none;
  body::Motion r = m;
  generate::align_and_slerp(r, {20, 20}, opt);
  EXPECT_EQ(r.rots, m0.rots);
  EXPECT_EQ(r.trans, m0.trans);
  opt.align = Align::translation;
  generate::align_and_slerp(m, {20, 20}, opt);
  EXPECT_EQ(m.rots, m0.rots);  // no turn
  EXPECT_NEAR(m.trans[20].x, m.trans[19].x, 1e-12);
  EXPECT_NEAR(m.trans[20].y, m.trans[19].y, 1e-12);
  EXPECT_EQ(m.trans[25].z, m0.trans[25].z);
  // Velocities kept as they were (not turned).
  EXPECT_ALL_NEAR(xy_velocities(m, 20, 20), xy_velocities(m0, 20, 20), 1e-12);
}

TEST(AlignSlerp, ThreeActionsAndWindowWithoutAlignment) {
  // W > 0 with no alignment: only the gaps change, and each boundary uses its own ends.
  const int64_t W = 4;
  auto m = blank(45);
  walker(m, 0, 15, 0.0, 0.02);
  walker(m, 15, 15, 0.7, 0.02);
  walker(m, 30, 15, -0.4, 0.02);
  const body::Motion m0 = m;
  generate::GenerateOptions opt;
  opt.slerp_window = W;
  opt.align = Align::none;
  generate::align_and_slerp(m, {15, 15, 15}, opt);
  const auto w = geometry::slerp_weights(int(W));
  for (int64_t t = 0; t < 45; ++t) {
    const bool gap = (t >= 15 && t < 15 + W) || (t >= 30 && t < 30 + W);
    if (!gap) {
      EXPECT_EQ(m.trans[size_t(t)], m0.trans[size_t(t)]) << t;
      EXPECT_EQ(root(m, t), m0.rots[size_t(t * kNumJoints)]) << t;
      continue;
    }
    const int64_t end = t < 30 ? 14 : 29, k = t - end - 1;
    const double a = w[size_t(k)];
    const Mat3 expect = geometry::quaternion_to_matrix(geometry::slerp(
        geometry::matrix_to_quaternion(root(m, end)), geometry::matrix_to_quaternion(root(m, end + 1 + W)), a));
    EXPECT_LE(mat_diff(root(m, t), expect), 1e-12) << t;
    EXPECT_LE(vec_diff(m.trans[size_t(t)], (1 - a) * m.trans[size_t(end)] + a * m.trans[size_t(end + 1 + W)]), 1e-12)
        << t;
  }
}

TEST(Generator, AllMethodsProduceTheRequestedFrames) {
  const std::vector<Action> actions = {{"walk forward", 45}, {"turn around", 30}, {"sit down", 40}};
  for (auto method : {Method::teach, Method::independent, Method::joint}) {
    SCOPED_TRACE(std::string(to_string(method)));
    TinyModel tiny(method);
    const auto& gen = tiny.gen;
    EXPECT_EQ(gen.method(), method);
    EXPECT_EQ(gen.model_config().past_frames() > 0, method == Method::teach);
    generate::GenerateOptions opt;
    auto r = gen.generate(actions, opt);
    EXPECT_EQ(r.frames, 115);
    EXPECT_EQ(r.lengths, (std::vector<int64_t>{45, 30, 40}));
    EXPECT_EQ(r.texts, (std::vector<std::string>{"walk forward", "turn around", "sit down"}));
    EXPECT_EQ(r.rots.size(), size_t(115 * kNumJoints * 9));
    EXPECT_EQ(r.transl.size(), size_t(115 * 3));
    EXPECT_EQ(r.joints.size(), size_t(115 * kNumJoints * 3));
    for (double v : r.joints) ASSERT_TRUE(std::isfinite(v));
    // Same seed, same motion; another seed, another motion; the mean ignores the seed.
    auto again = gen.generate(actions, opt);
    EXPECT_EQ(r.joints, again.joints);
    opt.seed = 1;
    EXPECT_NE(gen.generate(actions, opt).joints, r.joints);
    opt.mean = true;
    auto m1 = gen.generate(actions, opt);
    EXPECT_NE(m1.joints, r.joints);
    opt.seed = 2;
    EXPECT_EQ(gen.generate(actions, opt).joints, m1.joints);
    // generate() is decode_actions, postprocess and FK.
    opt.seed = 0, opt.mean = false;
    const auto parts = gen.decode_actions(actions, opt);
    const auto motion = gen.postprocess(parts, actions, opt);
    EXPECT_EQ(generate::to_motion_result(motion, actions, gen.meta().fps).joints, r.joints);
  }
}

TEST(Generator, DecodedPartsHaveTheActionsFrames) {
  const std::vector<Action> actions = {{"walk forward", 20}, {"sit down", 12}};
  const int64_t F = features::kFeatureDim;
  for (auto method : {Method::teach, Method::independent, Method::joint}) {
    SCOPED_TRACE(std::string(to_string(method)));
    TinyModel tiny(method);
    generate::GenerateOptions opt;  // W = 8
    const auto parts = tiny.gen.decode_actions(actions, opt);
    if (method == Method::joint) {
      ASSERT_EQ(parts.size(), 1u);  // one pass over "walk forward, sit down"
      EXPECT_EQ(parts[0].size(), size_t(32 * F));
      continue;
    }
    ASSERT_EQ(parts.size(), 2u);
    EXPECT_EQ(parts[0].size(), size_t(20 * F));
    ASSERT_EQ(parts[1].size(), size_t(12 * F));
    // The W frames before the second action are placeholders (zeros) that Slerp fills.
    for (int64_t i = 0; i < 8 * F; ++i) ASSERT_EQ(parts[1][size_t(i)], 0.0f) << i;
    bool nonzero = false;
    for (int64_t i = 8 * F; i < 12 * F; ++i) nonzero |= parts[1][size_t(i)] != 0.0f;
    EXPECT_TRUE(nonzero);
  }
}

TEST(Generator, TeachConditionsOnThePast) {
  // Changing action 1 changes action 2 (through its past frames) only for TEACH.
  generate::GenerateOptions opt;
  opt.mean = true, opt.slerp_window = 0;
  for (auto method : {Method::teach, Method::independent}) {
    SCOPED_TRACE(std::string(to_string(method)));
    TinyModel tiny(method);
    auto a = tiny.gen.decode_actions({{"walk forward", 30}, {"sit down", 30}}, opt);
    auto b = tiny.gen.decode_actions({{"jump high", 30}, {"sit down", 30}}, opt);
    ASSERT_EQ(a.size(), 2u);
    ASSERT_EQ(b.size(), 2u);
    EXPECT_GT(max_diff(a[0], b[0]), 1e-6);  // the first actions differ in both
    const double d = max_diff(a[1], b[1]);
    if (method == Method::teach)
      EXPECT_GT(d, 1e-6);
    else
      EXPECT_EQ(d, 0.0);
  }
}

TEST(Generator, TravelFrameTurnsThePastAndTheLaterActions) {
  // A TEACH model of action_frame travel decodes each later action in the frame of the direction
  // the previous one ended travelling in (features::next_action_angle): its past is turned into
  // that frame, and the decoded frames are turned back into the first action's. Built here from
  // the network's own passes and compared with decode_actions (mean latents, W = 0).
  test::TempDir d;
  const auto cfg = test::tiny_config(Method::teach, test::WordHashEncoder::kDim);
  test::write_random_model(d / "shared.safetensors", cfg, Method::teach, test::WordHashEncoder().id(), 3);
  test::write_random_model(d / "travel.safetensors", cfg, Method::teach, test::WordHashEncoder().id(), 3,
                           ActionFrame::travel);
  auto text = std::make_shared<test::WordHashEncoder>();
  const auto net = std::make_shared<infer::TeachNet>(formats::read_model_file(d / "travel.safetensors"), "travel");
  EXPECT_EQ(net->meta().action_frame, ActionFrame::travel);
  const generate::Generator travel(net, text), shared(d / "shared.safetensors", text);
  generate::GenerateOptions opt;
  opt.mean = true, opt.slerp_window = 0;
  const std::vector<Action> actions = {{"walk forward", 30}, {"sit down", 25}, {"wave", 20}};
  const auto got = travel.decode_actions(actions, opt), released = shared.decode_actions(actions, opt);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], released[0]);  // the first action is decoded as released
  EXPECT_GT(max_diff(got[1], released[1]), 1e-4);

  const int64_t D = cfg.latent_dim, F = features::kFeatureDim, P = cfg.hist_frames;
  const features::Normalizer norm(net->meta().feat_mean, net->meta().feat_std);
  auto turn = [&](std::vector<float> f, double angle) {  // normalized features, turned
    std::vector<double> u(f.begin(), f.end());
    norm.unnormalize(u);
    features::turn_features(u, angle);
    norm.normalize(u);
    return std::vector<float>(u.begin(), u.end());
  };
  infer::Workspace ws;
  std::vector<float> mu(static_cast<size_t>(D)), logvar(static_cast<size_t>(D)), past;
  std::vector<float> prev;
  for (size_t i = 0; i < actions.size(); ++i) {
    double angle = 0;
    if (i > 0) {
      std::vector<double> u(prev.begin(), prev.end());
      norm.unnormalize(u);
      angle = features::next_action_angle(u);
      past = turn(std::vector<float>(prev.end() - P * F, prev.end()), angle);
    }
    const auto tf = text->encode(actions[i].text);
    net->text_encoder().forward(tf->tokens.data(), tf->length, past.empty() ? nullptr : past.data(), mu.data(),
                                logvar.data(), ws, 1);
    std::vector<float> f(size_t(actions[i].frames * F));
    net->decoder().forward(mu.data(), actions[i].frames, f.data(), ws, 1);
    if (i > 0) f = turn(f, -angle);
    ASSERT_EQ(f.size(), got[i].size());
    EXPECT_LT(max_diff(f, got[i]), 1e-5) << i;
    prev = f;
  }
}

TEST(Generator, FixedNoise) {
  const std::vector<Action> actions = {{"walk forward", 30}, {"turn around", 30}};
  for (auto method : {Method::teach, Method::independent, Method::joint}) {
    SCOPED_TRACE(std::string(to_string(method)));
    TinyModel tiny(method);
    const auto& gen = tiny.gen;
    const int64_t D = gen.model_config().latent_dim;
    std::vector<size_t> calls;
    auto ones = [&](size_t index, float* eps, int64_t dim) {
      EXPECT_EQ(dim, D);
      calls.push_back(index);
      for (int64_t i = 0; i < dim; ++i) eps[i] = 1.0f;
    };
    generate::GenerateOptions opt;
    const auto a = gen.generate(actions, opt, ones);
    // One draw per decoder pass, in action order.
    EXPECT_EQ(calls, method == Method::joint ? std::vector<size_t>{0} : (std::vector<size_t>{0, 1}));
    // Fixed noise ignores the seed.
    opt.seed = 7;
    EXPECT_EQ(gen.generate(actions, opt, ones).joints, a.joints);
    // Zero noise is the mean; the mean draws no noise.
    auto zeros = [](size_t, float* eps, int64_t dim) { std::fill(eps, eps + dim, 0.0f); };
    opt.mean = true;
    calls.clear();
    const auto mean = gen.generate(actions, opt, ones);
    EXPECT_TRUE(calls.empty());
    opt.mean = false;
    EXPECT_EQ(gen.generate(actions, opt, zeros).joints, mean.joints);
    EXPECT_NE(a.joints, mean.joints);
  }
}

TEST(Generator, ConcurrentCallsAgree) {
  TinyModel tiny(Method::teach);
  const std::vector<Action> actions = {{"walk forward", 30}, {"sit down", 25}};
  generate::GenerateOptions opt;
  opt.seed = 5;
  const auto want = tiny.gen.generate(actions, opt);
  std::vector<body::MotionResult> got(4);
  std::vector<std::thread> pool;
  for (size_t i = 0; i < got.size(); ++i) pool.emplace_back([&, i] { got[i] = tiny.gen.generate(actions, opt); });
  for (auto& t : pool) t.join();
  for (const auto& g : got) EXPECT_EQ(g.joints, want.joints);
}

TEST(Generator, RejectsBadDurations) {
  TinyModel tiny(Method::teach);
  generate::GenerateOptions opt;
  auto expect = [&](const std::vector<Action>& a, const std::string& needle) {
    try {
      tiny.gen.generate(a, opt);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  };
  expect({}, "no actions");
  expect({{"walk", 8}}, "must exceed W = 8 and P = 5");
  expect({{"walk", 60}, {"  ", 60}}, "empty text");
  expect({{"walk", 100000}}, "at most 4000 frames");
  opt.slerp_window = 121;
  expect({{"walk", 200}}, "Slerp window must be 0..120");
  // Without Slerp the bound is P alone.
  opt.slerp_window = 0;
  expect({{"walk", 5}}, "must exceed W = 0 and P = 5");
  EXPECT_EQ(tiny.gen.generate({{"walk", 6}}, opt).frames, 6);
  // decode_actions validates too.
  EXPECT_THROW(tiny.gen.decode_actions({}, opt), Error);
}

TEST(Generator, JointIsBoundedByOnePass) {
  TinyModel tiny(Method::joint);
  const int64_t max = tiny.gen.max_frames();
  ASSERT_GT(max, 0);
  generate::GenerateOptions opt;
  opt.slerp_window = 0;
  // Each action alone is allowed; together they exceed the decoder's positional table.
  const int64_t half = std::min<int64_t>(max / 2 + 1, generate::kMaxActionFrames);
  if (2 * half <= max) GTEST_SKIP() << "the decoder's table (" << max << ") is beyond two actions of 4000 frames";
  try {
    tiny.gen.validate({{"walk", half}, {"sit", half}}, opt);
    ADD_FAILURE() << "accepted " << 2 * half << " frames for a table of " << max;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("too long"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(tiny.gen.validate({{"walk", half}}, opt));
}

TEST(Generator, ModelAndTextEncoderMustMatch) {
  // The model file names the encoder it was trained with; another one is refused.
  test::TempDir d;
  const auto p = d / "m.safetensors";
  test::write_random_model(p, test::tiny_config(Method::teach, 8), Method::teach, {"use-lite", "", 8}, 1);
  try {
    generate::Generator gen(p, std::make_shared<test::WordHashEncoder>());
    ADD_FAILURE() << "accepted a word-hash encoder for a use-lite model";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("use-lite"), std::string::npos) << m;
    EXPECT_NE(m.find("word-hash"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  EXPECT_THROW(generate::Generator(d / "missing.safetensors", std::make_shared<test::WordHashEncoder>()), Error);
}

TEST(Generator, ToMotionResult) {
  auto m = blank(10);
  walker(m, 0, 10, 0.3, 0.05);
  const auto r = generate::to_motion_result(m, {{"walk", 6}, {"stop", 4}}, 20);
  EXPECT_EQ(r.fps, 20);
  EXPECT_EQ(r.frames, 10);
  EXPECT_EQ(r.lengths, (std::vector<int64_t>{6, 4}));
  EXPECT_EQ(r.action_at(5), 0);
  EXPECT_EQ(r.action_at(6), 1);
  EXPECT_EQ(r.rots, test::flat(m.rots));
  EXPECT_EQ(r.transl, test::flat(m.trans));
  // The joints are the forward kinematics of the motion (the pelvis: translation + rest offset).
  const auto fk = body::forward_kinematics(m.rots, m.trans);
  EXPECT_EQ(r.joints, test::flat(fk));
  const Vec3 pelvis = m.trans[3] + body::rest_offsets()[0];
  EXPECT_EQ(r.joint(3, 0), (std::array<double, 3>{pelvis.x, pelvis.y, pelvis.z}));
}
