// teach-train import-official on a checkpoint in the released format (tests/ref/official_ckpt.py:
// torch.save of a Lightning-style dict, the released key names, random weights, the tiny
// DistilBERT of tests/ref/distilbert_ref.py), then generation with the imported model in the
// core against the PyTorch forward of the released architecture (tests/ref/teach_model_ref.py's
// modules, float64) on the same weights and noise: the decoder's features per action within 1e-5
// relative, and the joints of both feature sets through the core's inversion, alignment, Slerp
// and FK within 1e-4 m.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>

#include "errors.h"
#include "teach/body/fk.h"
#include "teach/core/random.h"
#include "teach/generate/generator.h"
#include "teach/text/text_encoder.h"
#include "teach_train/import/import_official.h"
#include "test_util.h"

using namespace teach;

namespace {

struct Fixture {
  test::TempDir dir;
  std::filesystem::path bert, ckpt_dir, model;
  Fixture() : bert(dir / "bert" / "safetensors"), ckpt_dir(dir / "ckpt"), model(dir / "model.safetensors") {
    test::run_python("tests/ref/distilbert_ref.py", "make " + (dir / "bert").string());
    test::run_python("tests/ref/official_ckpt.py", "make " + ckpt_dir.string() + " " + bert.string());
  }
};

TEST(ImportOfficial, GeneratesAsTheReleasedArchitecture) {
  Fixture f;
  const auto sum = train::import_official(f.ckpt_dir / "teach.ckpt", f.bert, f.ckpt_dir, f.model);
  EXPECT_EQ(sum.distilbert_checked, 36);  // 4 embedding + 2 x 16 layer tensors
  EXPECT_EQ(sum.distilbert_max_diff, 0.0);
  EXPECT_EQ(sum.dropped, 36 + 24 + 3);  // text_model, motionTransEncoder, positional tables
  const generate::Generator gen(f.model, text::make_default_text_encoder(f.bert));
  EXPECT_EQ(gen.meta().config.num_heads, 2);  // from hyper_parameters
  EXPECT_EQ(gen.meta().text_encoder.name, "distilbert");

  const std::vector<std::string> texts = {"a person walks", "wave hello",   "turn around", "kick",
                                          "sit down",       "jump forward", "run",         "stand still"};
  std::mt19937_64 rng(21);
  nlohmann::json in = {{"sequences", nlohmann::json::array()}};
  std::vector<std::vector<teach::Action>> seqs;
  std::vector<generate::GenerateOptions> opts;
  std::vector<std::vector<std::vector<float>>> ours;
  for (int k = 0; k < 12; ++k) {
    std::vector<teach::Action> seq;
    for (int i = 0; i < 1 + k % 4; ++i) seq.push_back({texts[rng() % texts.size()], int64_t(15 + rng() % 60)});
    generate::GenerateOptions opt;
    opt.slerp_window = k % 2 ? 8 : 0;
    opt.align = k % 3 ? Align::full : Align::translation;
    std::vector<std::vector<float>> eps;
    auto stream = std::make_shared<NormalStream>(100 + k);
    const auto noise = generate::NoiseFn([&eps, stream](size_t, float* e, int64_t D) {
      stream->fill(e, D);
      eps.emplace_back(e, e + D);
    });
    ours.push_back(gen.decode_actions(seq, opt, noise));
    nlohmann::json j = {{"W", opt.slerp_window}, {"eps", eps}};
    for (const auto& a : seq) j["texts"].push_back(a.text), j["frames"].push_back(a.frames);
    in["sequences"].push_back(j);
    seqs.push_back(seq), opts.push_back(opt);
  }
  test::write_text(f.dir / "in.json", in.dump());
  test::run_python("tests/ref/official_ckpt.py", "run " + (f.ckpt_dir / "teach.ckpt").string() + " " + f.bert.string() +
                                                     " " + (f.dir / "in.json").string() + " " +
                                                     (f.dir / "out.json").string());
  const auto ref = nlohmann::json::parse(test::read_text(f.dir / "out.json"));
  ASSERT_EQ(ref.size(), seqs.size());
  double feat = 0, rel = 0, joints = 0;
  int64_t frames = 0, actions = 0;
  for (size_t k = 0; k < seqs.size(); ++k) {
    std::vector<std::vector<float>> theirs;
    double diff = 0, scale = 0;
    ASSERT_EQ(ref[k].size(), ours[k].size());
    for (size_t i = 0; i < ours[k].size(); ++i) {
      const auto r = ref[k][i].get<std::vector<double>>();
      ASSERT_EQ(r.size(), ours[k][i].size()) << "sequence " << k << " action " << i;
      theirs.emplace_back(r.begin(), r.end());
      for (size_t j = 0; j < r.size(); ++j)
        diff = std::max(diff, std::abs(ours[k][i][j] - r[j])), scale = std::max(scale, std::abs(r[j]));
      ++actions;
    }
    feat = std::max(feat, diff), rel = std::max(rel, diff / std::max(scale, 1e-30));
    const auto ma = gen.postprocess(ours[k], seqs[k], opts[k]), mb = gen.postprocess(theirs, seqs[k], opts[k]);
    const auto ja = body::forward_kinematics(ma.rots, ma.trans), jb = body::forward_kinematics(mb.rots, mb.trans);
    for (size_t n = 0; n < ja.size(); ++n) joints = std::max(joints, norm(ja[n] - jb[n]));
    frames += ma.frames();
  }
  std::printf(
      "import-official: %zu sequences, %lld actions, %lld frames; features max |diff| %.2e (relative %.2e), joints "
      "max |diff| %.2e m\n",
      seqs.size(), (long long)actions, (long long)frames, feat, rel, joints);
  EXPECT_LE(rel, 1e-5);
  EXPECT_LE(joints, 1e-4);
}

}  // namespace
