#include <gtest/gtest.h>
#include <torch/torch.h>

#include <fstream>

#include "teach/core/error.h"
#include "teach/features/rfeats.h"
#include "teach/generate/generator.h"
#include "teach/formats/prompts.h"
#include "teach/geometry/rotation.h"
#include "teach/geometry/slerp.h"
#include "tensor_util.h"
#include "test_util.h"
#include "word_hash_encoder.h"

using namespace teach;
using generate::Action;

namespace {

// A walking, standing body in the Z-up world: T frames, heading `yaw`, moving along its x.
void walker(at::Tensor rots, at::Tensor transl, double yaw, double speed) {
  const int64_t T = rots.size(0);
  auto stand = geometry::axis_angle_to_matrix(torch::tensor({M_PI / 2, 0.0, 0.0}, torch::kFloat64));
  auto turn = geometry::rotation_z(torch::tensor(yaw, torch::kFloat64));
  rots.copy_(torch::eye(3, torch::kFloat64).expand({T, 22, 3, 3}));
  rots.select(1, 0).copy_(torch::matmul(turn, stand).expand({T, 3, 3}));
  transl.select(1, 0).copy_(torch::arange(T, torch::kFloat64) * speed + 5.0);
  transl.select(1, 1).fill_(-2.0);
  transl.select(1, 2).fill_(0.9);
}

generate::Generator tiny_generator(generate::Method method) {
  model::ModelConfig c;
  c.kind = method == generate::Method::teach ? "teach" : "temos";
  c.text_dim = 8, c.latent_dim = 16, c.ff_size = 32, c.num_layers = 1, c.num_heads = 2, c.dropout = 0.1;
  torch::manual_seed(3);
  features::Normalizer norm(torch::zeros({135}, torch::kFloat64), torch::full({135}, 0.1, torch::kFloat64));
  return generate::Generator(model::TeachModel(c), method, norm, std::make_shared<test::WordHashEncoder>());
}

}  // namespace

TEST(AlignSlerp, FullAlignmentJoinsHeadingAndPosition) {
  // Two actions of 30 frames: the second faces elsewhere and starts far away.
  const int64_t T = 60, W = 8;
  auto rots = torch::zeros({T, 22, 3, 3}, torch::kFloat64), transl = torch::zeros({T, 3}, torch::kFloat64);
  walker(rots.narrow(0, 0, 30), transl.narrow(0, 0, 30), 0.0, 0.02);
  walker(rots.narrow(0, 30, 30), transl.narrow(0, 30, 30), 1.3, 0.03);
  transl.narrow(0, 30, 30).select(1, 0).add_(40.0);
  auto original_first = rots[30 + W][0].clone();
  auto second_vel = features::trajectory_velocity(transl.narrow(0, 30 + W, 30 - W).narrow(1, 0, 2)).clone();
  generate::GenerateOptions opt;
  opt.slerp_window = W;
  generate::align_and_slerp(rots, transl, {30, 30}, opt);
  // The aligned action starts exactly at the previous last frame's ground position, height kept.
  EXPECT_TENSOR_NEAR(transl[30 + W].narrow(0, 0, 2), transl[29].narrow(0, 0, 2), 1e-12);
  EXPECT_NEAR(transl[40][2].item<double>(), 0.9, 1e-12);
  // Its root was turned by R = Rz(aa_z(first) - aa_z(previous last)), G0 <- R^T G0 (the
  // released approximation of the heading difference: the axis-angle z of a standing body is
  // not its yaw, so the true facing still differs by some degrees).
  const double offset = geometry::axis_angle_heading(original_first).item<double>() -
                        geometry::axis_angle_heading(rots[29][0]).item<double>();
  auto R = geometry::rotation_z(torch::tensor(offset, torch::kFloat64));
  EXPECT_TENSOR_NEAR(rots[30 + W][0], torch::matmul(R.transpose(0, 1), original_first), 1e-12);
  // Its velocities were turned, not scaled: same speeds.
  auto vel = features::trajectory_velocity(transl.narrow(0, 30 + W, 30 - W).narrow(1, 0, 2));
  EXPECT_TENSOR_NEAR(vel.norm(2, -1), second_vel.norm(2, -1), 1e-12);
  // The gap is the Slerp of its two ends with weights linspace(0,1,W+2)[1:-1]; translation lerped.
  auto q0 = geometry::matrix_to_quaternion(rots[29]), q1 = geometry::matrix_to_quaternion(rots[30 + W]);
  auto w = geometry::slerp_weights(W, torch::kFloat64);
  for (int64_t k = 0; k < W; ++k) {
    auto expect = geometry::quaternion_to_matrix(geometry::slerp(q0, q1, w[k].expand({22})));
    EXPECT_TENSOR_NEAR(rots[30 + k], expect, 1e-12);
    const double a = w[k].item<double>();
    EXPECT_TENSOR_NEAR(transl[30 + k], (1 - a) * transl[29] + a * transl[30 + W], 1e-12);
  }
}

TEST(AlignSlerp, TranslationOnlyAndNone) {
  const int64_t T = 40;
  auto rots = torch::zeros({T, 22, 3, 3}, torch::kFloat64), transl = torch::zeros({T, 3}, torch::kFloat64);
  walker(rots.narrow(0, 0, 20), transl.narrow(0, 0, 20), 0.0, 0.02);
  walker(rots.narrow(0, 20, 20), transl.narrow(0, 20, 20), 1.0, 0.02);
  auto r0 = rots.clone(), t0 = transl.clone();
  generate::GenerateOptions opt;
  opt.slerp_window = 0;
  opt.align = generate::Align::none;
  auto r = rots.clone(), t = transl.clone();
  generate::align_and_slerp(r, t, {20, 20}, opt);
  EXPECT_TENSOR_NEAR(r, r0, 0.0);
  EXPECT_TENSOR_NEAR(t, t0, 0.0);
  opt.align = generate::Align::translation;
  generate::align_and_slerp(rots, transl, {20, 20}, opt);
  EXPECT_TENSOR_NEAR(rots, r0, 0.0);  // no turn
  EXPECT_TENSOR_NEAR(transl[20].narrow(0, 0, 2), transl[19].narrow(0, 0, 2), 1e-12);
}

TEST(Generator, AllMethodsProduceTheRequestedFrames) {
  const std::vector<Action> actions = {{"walk forward", 45}, {"turn around", 30}, {"sit down", 40}};
  for (auto method : {generate::Method::teach, generate::Method::independent, generate::Method::joint}) {
    auto gen = tiny_generator(method);
    generate::GenerateOptions opt;
    auto r = gen.generate(actions, opt);
    EXPECT_EQ(r.frames, 115);
    EXPECT_EQ(r.lengths, (std::vector<int64_t>{45, 30, 40}));
    EXPECT_EQ(r.texts[2], "sit down");
    // Same seed, same motion; another seed, another motion; the mean ignores the seed.
    auto again = gen.generate(actions, opt);
    EXPECT_EQ(r.joints, again.joints);
    opt.seed = 1;
    EXPECT_NE(gen.generate(actions, opt).joints, r.joints);
    opt.mean = true;
    auto m1 = gen.generate(actions, opt);
    opt.seed = 2;
    EXPECT_EQ(gen.generate(actions, opt).joints, m1.joints);
  }
}

TEST(Generator, TeachConditionsOnThePast) {
  // Changing action 1 changes action 2 (through its past frames) only for TEACH.
  generate::GenerateOptions opt;
  opt.mean = true, opt.slerp_window = 0;
  for (auto method : {generate::Method::teach, generate::Method::independent}) {
    auto gen = tiny_generator(method);
    auto a = gen.decode_actions({{"walk forward", 30}, {"sit down", 30}}, opt);
    auto b = gen.decode_actions({{"jump high", 30}, {"sit down", 30}}, opt);
    const double d = (a[1] - b[1]).abs().max().item<double>();
    if (method == generate::Method::teach) EXPECT_GT(d, 1e-6);
    else EXPECT_EQ(d, 0.0);
  }
}

TEST(Generator, RejectsBadDurations) {
  auto gen = tiny_generator(generate::Method::teach);
  generate::GenerateOptions opt;
  auto expect = [&](const std::vector<Action>& a, const std::string& needle) {
    try {
      gen.generate(a, opt);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect({}, "no actions");
  expect({{"walk", 8}}, "must exceed W = 8 and P = 5");
  expect({{"walk", 60}, {"  ", 60}}, "empty text");
  expect({{"walk", 100000}}, "at most 4000 frames");
}

TEST(Prompts, ArgumentsAndFiles) {
  auto a = generate::actions_from_args({"walk forward", "2.5", "sit down", "2"});
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].text, "walk forward");
  EXPECT_EQ(a[0].frames, 75);
  EXPECT_EQ(a[1].frames, 60);
  EXPECT_THROW(generate::actions_from_args({"walk forward"}), Error);
  EXPECT_THROW(generate::actions_from_args({"walk", "two"}), Error);
  EXPECT_THROW(generate::actions_from_args({"walk", "-1"}), Error);
  EXPECT_THROW(generate::actions_from_args({"walk", "nan"}), Error);
  EXPECT_THROW(generate::actions_from_args({"walk", "99999"}), Error);
  test::TempDir dir;
  test::write_text(dir / "a.json", R"({"text": ["walk forward", "wave the right hand"], "lengths": [60, 45]})");
  auto j = generate::actions_from_file(dir / "a.json");
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[1].text, "wave the right hand");
  EXPECT_EQ(j[1].frames, 45);
  test::write_text(dir / "a.csv", "text,seconds\n\"walk, then stop\",2\nsit down,1.5\n");
  auto c = generate::actions_from_file(dir / "a.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].text, "walk, then stop");
  EXPECT_EQ(c[1].frames, 45);
  test::write_text(dir / "a.txt", "# my sequence\nwalk forward # 2\n\nturn around # 1.5\n");
  auto t = generate::actions_from_file(dir / "a.txt");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].text, "turn around");
  for (const auto& [name, text] : std::vector<std::pair<std::string, std::string>>{
           {"b.json", R"({"text": ["a"], "lengths": [1, 2]})"},
           {"c.json", R"({"text": ["a"], "lengths": [1.5]})"},
           {"d.json", "{not json"},
           {"e.csv", "walk forward\n"},
           {"f.txt", "walk forward\n"},
           {"g.txt", "# only a comment\n"}}) {
    test::write_text(dir / name, text);
    EXPECT_THROW(generate::actions_from_file(dir / name), Error) << name;
  }
  EXPECT_THROW(generate::actions_from_file(dir / "missing.json"), Error);
}
