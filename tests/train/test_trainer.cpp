#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>

#include "teach/core/error.h"
#include "teach/data/dataset_motion.h"
#include "teach/features/rfeats.h"
#include "teach/geometry/rotation.h"
#include "teach/prepare/prepare.h"
#include "teach_train/model/losses.h"
#include "teach_train/model/model_io.h"
#include "teach_train/train/trainer.h"
#include "test_util.h"
#include "word_hash_encoder.h"

using namespace teach;

namespace {

// Two clips of random smooth motion with pairs and segments, statistics computed.
data::Dataset synthetic_dataset() {
  data::Dataset ds;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(5);
  const std::vector<std::pair<std::string, bool>> clips = {
      {"walk forward", false}, {"sit down", false}, {"wave", true}};
  for (size_t c = 0; c < clips.size(); ++c) {
    const int64_t T = 120;
    auto aa = (torch::randn({T / 10 + 1, 22, 3}, gen, torch::kFloat64) * 0.3);
    aa = torch::nn::functional::interpolate(aa.permute({1, 2, 0}), torch::nn::functional::InterpolateFuncOptions()
                                                                       .size(std::vector<int64_t>{T})
                                                                       .mode(torch::kLinear)
                                                                       .align_corners(true))
             .permute({2, 0, 1});
    aa = aa.contiguous();
    const double* a = aa.data_ptr<double>();
    const int32_t ci = int32_t(ds.clips.size());
    ds.clips.push_back(
        {"clip" + std::to_string(c), clips[c].first, "synthetic", ds.total_frames(), T, clips[c].second});
    for (int64_t t = 0; t < T; ++t) {
      for (int j = 0; j < 22; ++j) {
        const double* v = a + (t * 22 + j) * 3;
        for (double x : geometry::matrix_to_rot6d(geometry::axis_angle_to_matrix({v[0], v[1], v[2]})))
          ds.rot6d.push_back(float(x));
      }
      ds.trans.insert(ds.trans.end(), {float(t * 0.01), 0.0f, 0.9f});
    }
    ds.segments.push_back({ci, 0, T, clips[c].first});
    for (int64_t a = 0; a + 60 <= T; a += 20)
      ds.pairs.push_back(
          {ci, a, a + 30, a + 30, a + 60, clips[c].first, "turn around", false, data::PairSource::window, 1});
  }
  prepare::compute_statistics(ds);
  return ds;
}

train::TrainConfig tiny(const std::string& method) {
  nlohmann::json j = {{"method", method},
                      {"model",
                       {{"latent_dim", 16},
                        {"ff_size", 32},
                        {"num_layers", 1},
                        {"num_heads", 2},
                        {"dropout", 0.1},
                        {"hist_frames", 5},
                        {"text_dim", 8}}},
                      {"batch_size", 3},
                      {"lr", 1e-3},
                      {"steps", 12},
                      {"log_every", 1},
                      {"val_every", 4},
                      {"checkpoint_every", 6},
                      {"val_batches", 1},
                      {"seed", 7}};
  return train::TrainConfig::from_json(j);
}

}  // namespace

TEST(TrainConfig, ParsesAndRejects) {
  nlohmann::json j = {{"method", "teach"}, {"model", {{"latent_dim", 64}}}};
  train::TrainConfig::apply_set(j, "model.num_layers=3");
  train::TrainConfig::apply_set(j, "lr=0.001");
  train::TrainConfig::apply_set(j, "method=joint");
  auto c = train::TrainConfig::from_json(j);
  EXPECT_EQ(c.model.num_layers, 3);
  EXPECT_EQ(c.model.latent_dim, 64);
  EXPECT_EQ(c.model.method, Method::joint);
  EXPECT_EQ(c.model.traits().kind, "temos");
  EXPECT_DOUBLE_EQ(c.lr, 0.001);
  // Loss weights: the released 1e-5 unless set; kept through to_json (checkpoints carry them).
  EXPECT_DOUBLE_EQ(c.kl_weight, 1e-5);
  EXPECT_DOUBLE_EQ(c.latent_weight, 1e-5);
  train::TrainConfig::apply_set(j, "kl_weight=1e-3");
  c = train::TrainConfig::from_json(j);
  EXPECT_DOUBLE_EQ(c.kl_weight, 1e-3);
  EXPECT_DOUBLE_EQ(train::TrainConfig::from_json(c.to_json()).kl_weight, 1e-3);
  EXPECT_THROW(train::TrainConfig::from_json({{"kl_weight", -1}}), Error);
  EXPECT_DOUBLE_EQ(c.text_recons_weight, 1.0);
  train::TrainConfig::apply_set(j, "text_recons_weight=0.25");
  EXPECT_DOUBLE_EQ(train::TrainConfig::from_json(train::TrainConfig::from_json(j).to_json()).text_recons_weight, 0.25);
  EXPECT_THROW(train::TrainConfig::from_json({{"text_recons_weight", -0.5}}), Error);
  EXPECT_DOUBLE_EQ(c.velocity_weight, 0.0);
  train::TrainConfig::apply_set(j, "velocity_weight=2");
  EXPECT_DOUBLE_EQ(train::TrainConfig::from_json(train::TrainConfig::from_json(j).to_json()).velocity_weight, 2.0);
  EXPECT_THROW(train::TrainConfig::from_json({{"velocity_weight", 1e4}}), Error);
  EXPECT_THROW(train::TrainConfig::from_json({{"latent_weight", "big"}}), Error);
  EXPECT_THROW(train::TrainConfig::from_json({{"metod", "teach"}}), Error);
  EXPECT_THROW(train::TrainConfig::from_json({{"method", "dance"}}), Error);
  EXPECT_THROW(train::TrainConfig::from_json({{"model", {{"latent_dim", 30}, {"num_heads", 4}}}}), Error);
  EXPECT_THROW(train::TrainConfig::from_json({{"model", {{"layers", 2}}}}), Error);
  EXPECT_THROW(train::TrainConfig::from_json({{"batch_size", "eight"}}), Error);
  EXPECT_THROW(train::TrainConfig::apply_set(j, "no_equals_sign"), Error);
  // The canonical frame: the released heading unless set.
  EXPECT_EQ(c.facing, Facing::heading);
  train::TrainConfig::apply_set(j, "facing=travel");
  EXPECT_EQ(train::TrainConfig::from_json(train::TrainConfig::from_json(j).to_json()).facing, Facing::travel);
  EXPECT_THROW(train::TrainConfig::from_json({{"facing", "north"}}), Error);
  // The second action's frame: shared (released) unless set; TEACH only.
  EXPECT_EQ(c.action_frame, ActionFrame::shared);
  nlohmann::json t = {{"method", "teach"}, {"action_frame", "travel"}};
  EXPECT_EQ(train::TrainConfig::from_json(train::TrainConfig::from_json(t).to_json()).action_frame,
            ActionFrame::travel);
  EXPECT_THROW(train::TrainConfig::from_json({{"method", "joint"}, {"action_frame", "travel"}}), Error);
  EXPECT_THROW(train::TrainConfig::from_json({{"action_frame", "own"}}), Error);
  // The shipped configs parse.
  for (const char* f :
       {"teach_small", "teach_paper", "independent_small", "joint_small", "independent_paper", "joint_paper"})
    EXPECT_NO_THROW(train::load_train_config(test::source_path(std::string("configs/") + f + ".json"))) << f;
}

// The learning-rate schedule by hand: constant is `lr` at every step; cosine is lr at step 0,
// lr/2 halfway, lr (1 + cos(pi/4)) / 2 a quarter in, and 0 at `steps`.
TEST(TrainConfig, LearningRateSchedule) {
  auto c = train::TrainConfig::from_json({{"lr", 4e-4}, {"steps", 100}});
  EXPECT_EQ(c.lr_schedule, train::LrSchedule::constant);
  EXPECT_DOUBLE_EQ(c.lr_at(0), 4e-4);
  EXPECT_DOUBLE_EQ(c.lr_at(77), 4e-4);
  c = train::TrainConfig::from_json({{"lr", 4e-4}, {"steps", 100}, {"lr_schedule", "cosine"}});
  EXPECT_EQ(c.lr_schedule, train::LrSchedule::cosine);
  EXPECT_DOUBLE_EQ(c.lr_at(0), 4e-4);
  EXPECT_NEAR(c.lr_at(25), 4e-4 * (1 + std::sqrt(0.5)) / 2, 1e-18);
  EXPECT_NEAR(c.lr_at(50), 2e-4, 1e-18);
  EXPECT_NEAR(c.lr_at(100), 0.0, 1e-18);
  EXPECT_LT(c.lr_at(99), c.lr_at(98));
  EXPECT_EQ(train::TrainConfig::from_json(c.to_json()).lr_schedule, train::LrSchedule::cosine);
  EXPECT_THROW(train::TrainConfig::from_json({{"lr_schedule", "linear"}}), Error);
  EXPECT_THROW(train::TrainConfig::from_json({{"lr_schedule", 1}}), Error);
}

// The schedule reaches the optimizer: every logged step carries the rate lr_at gives, and a
// cosine run resumes only to the length it decays over.
TEST(Trainer, CosineScheduleDrivesTheOptimizerAndPinsTheLength) {
  const auto ds = synthetic_dataset();
  auto text = std::make_shared<text::CachedTextEncoder>(std::make_shared<test::WordHashEncoder>());
  test::TempDir dir;
  auto cfg = tiny("teach");
  cfg.lr_schedule = train::LrSchedule::cosine;
  {
    train::Trainer t(cfg, ds, text, dir / "a");
    for (int64_t s = 0; s < 3; ++s) EXPECT_DOUBLE_EQ(t.train_step(s).lr, cfg.lr_at(s));
  }
  // Against the same run held at lr: equal through step 0's update (both at lr), apart after
  // step 1's (cosine has decayed), so the rate the schedule gives is the one applied.
  train::Trainer cos(cfg, ds, text, dir / "b");
  auto held = cfg;
  held.lr_schedule = train::LrSchedule::constant;
  train::Trainer flat(held, ds, text, dir / "c");
  std::vector<double> a, b;
  torch::manual_seed(1);
  for (int64_t s = 0; s < 3; ++s) a.push_back(cos.train_step(s).losses["total"]);
  torch::manual_seed(1);
  for (int64_t s = 0; s < 3; ++s) b.push_back(flat.train_step(s).losses["total"]);
  EXPECT_EQ(a[1], b[1]);
  EXPECT_NE(a[2], b[2]);
  { train::Trainer(cfg, ds, text, dir / "run").run(false, false); }
  auto longer = cfg;
  longer.steps = 24;
  try {
    train::Trainer(longer, ds, text, dir / "run").run(true, false);
    ADD_FAILURE() << "a cosine run resumed to another length";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("resumes only with steps=12"), std::string::npos) << e.what();
  }
}

TEST(Trainer, TravelFacingHasItsOwnStatistics) {
  // The synthetic clips move +x at 0.01 m per frame with random headings: in the travel frame
  // every pair moves along -x, so the statistics' vel_x mean is -0.01 (0 for the first frame)
  // with no spread; the samples are normalized with those statistics.
  const auto ds = synthetic_dataset();
  auto cfg = tiny("teach");
  const auto heading = train::training_normalizer(ds, cfg);
  EXPECT_EQ(heading.mean(), ds.mean);
  cfg.facing = Facing::travel;
  const auto travel = train::training_normalizer(ds, cfg);
  EXPECT_NEAR(travel.mean()[1], -0.01 * 59.0 / 60.0, 1e-6);
  EXPECT_NEAR(travel.mean()[2], 0.0, 1e-6);
  const auto samples = train::make_samples(ds, cfg, false);
  ASSERT_FALSE(samples.empty());
  const auto raw = data::pair_features(ds, ds.pairs[0], Facing::travel).feats;
  const double std_x = travel.std()[1];
  EXPECT_NEAR(train::pair_sample_features(ds, samples[0], cfg, travel).feats[5][1].item<double>(),
              (raw[5 * 135 + 1] - travel.mean()[1]) / (std_x + 1e-12), 1e-4);
}

TEST(Trainer, SecondActionInItsOwnTravelFrame) {
  // One clip: 30 frames walking +x, then 30 walking +y (facing +y all along), as one pair. With
  // action_frame travel, action 1 is featurized in its own travel frame (+y on -x), a quarter
  // turn from action 0's; action 0's features do not change.
  data::Dataset ds;
  const int64_t T = 60;
  ds.clips.push_back({"clip0", "walk", "synthetic", 0, T, false});
  const auto facing = geometry::matrix_to_rot6d(geometry::axis_angle_to_matrix({0.0, 0.0, 0.3}));
  for (int64_t t = 0; t < T; ++t) {
    for (int j = 0; j < 22; ++j)
      for (double x : j ? geometry::matrix_to_rot6d(Mat3::identity()) : facing) ds.rot6d.push_back(float(x));
    const double x = double(std::min<int64_t>(t, 29)) / 30.0, y = double(std::max<int64_t>(t - 29, 0)) / 30.0;
    ds.trans.insert(ds.trans.end(), {float(x), float(y), 0.9f});
  }
  ds.segments.push_back({0, 0, T, "walk"});
  ds.pairs.push_back({0, 0, 30, 30, T, "walk", "turn left", false, data::PairSource::window, 1});
  prepare::compute_statistics(ds);
  const auto& p = ds.pairs[0];
  const auto shared = data::pair_features(ds, p, Facing::travel);
  const auto own = data::pair_features(ds, p, Facing::travel, ActionFrame::travel);
  EXPECT_EQ(shared.turn_1, 0.0);
  EXPECT_NEAR(own.turn_1, std::numbers::pi / 2, 1e-6);
  ASSERT_EQ(own.feats.size(), shared.feats.size());
  for (size_t i = 0; i < 30 * 135; ++i) ASSERT_EQ(own.feats[i], shared.feats[i]) << i;
  for (int64_t t = 30; t < T; ++t) {  // frame 30's velocity is the first step along +y
    EXPECT_NEAR(own.feats[size_t(t * 135 + 1)], -1.0 / 30.0, 1e-6) << t;
    EXPECT_NEAR(own.feats[size_t(t * 135 + 2)], 0.0, 1e-6) << t;
  }
  // Its turn is the turn_features of the shared frame's numbers.
  std::vector<double> b(shared.feats.begin() + 30 * 135, shared.feats.end());
  features::turn_features(b, own.turn_1);
  for (size_t i = 0; i < b.size(); ++i) EXPECT_NEAR(own.feats[30 * 135 + i], b[i], 1e-12) << i;
  // The trainer's samples carry the turn, and its statistics are of these features.
  auto cfg = tiny("teach");
  cfg.facing = Facing::travel;
  cfg.action_frame = ActionFrame::travel;
  const auto norm = train::training_normalizer(ds, cfg);
  EXPECT_NEAR(norm.mean()[1], -1.0 / 30.0 * 59.0 / 60.0, 1e-6);
  const auto samples = train::make_samples(ds, cfg, false);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_NEAR(train::pair_sample_features(ds, samples[0], cfg, norm).turn_1, std::numbers::pi / 2, 1e-6);
}

TEST(Trainer, TurnedPastIsTheTurnOfTheFeatures) {
  // The differentiable turn of normalized features equals unnormalize, turn_features, normalize
  // on the root velocity and rows (1..8); the rest passes through untouched (the synthetic root
  // height has a near-zero spread, whose round trip would lose digits).
  const auto ds = synthetic_dataset();
  const features::Normalizer norm(ds.mean, ds.std);
  auto x = torch::randn({2, 5, 135}, torch::kFloat64);
  const auto angle = torch::tensor({0.7, -2.5}, torch::kFloat64);
  const auto [mean, divisor] = model::normalization_tensors(norm, torch::kFloat64);
  const auto got = model::turn_normalized_features(x, angle, mean, divisor);
  for (int64_t i = 0; i < 2; ++i) {
    const auto xi = x[i].contiguous();
    std::vector<double> f(xi.data_ptr<double>(), xi.data_ptr<double>() + xi.numel());
    norm.unnormalize(f);
    features::turn_features(f, angle[i].item<double>());
    norm.normalize(f);
    const auto gi = got[i].contiguous();
    for (size_t k = 0; k < f.size(); ++k) {
      const size_t d = k % 135;
      if (d >= 1 && d <= 8)
        ASSERT_NEAR(gi.data_ptr<double>()[k], f[k], 1e-9) << i << " " << k;
      else
        ASSERT_EQ(gi.data_ptr<double>()[k], xi.data_ptr<double>()[k]) << i << " " << k;
    }
  }
  EXPECT_THROW(model::turn_normalized_features(x, torch::zeros({3}, torch::kFloat64), mean, divisor), Error);
}

TEST(Trainer, DeterministicAndResumesExactly) {
  for (const std::string method : {"teach", "independent", "joint"}) {
    const auto ds = synthetic_dataset();
    auto text = std::make_shared<text::CachedTextEncoder>(std::make_shared<test::WordHashEncoder>());
    test::TempDir dir;
    const auto cfg = tiny(method);
    // Uninterrupted.
    std::vector<double> full;
    {
      train::Trainer t(cfg, ds, text, dir / "a");
      torch::manual_seed(cfg.seed);
      for (int64_t s = 0; s < 12; ++s) full.push_back(t.train_step(s).losses["total"]);
    }
    // Six steps, a checkpoint, a fresh trainer that resumes.
    std::vector<double> resumed;
    {
      train::Trainer t(cfg, ds, text, dir / "b");
      torch::manual_seed(cfg.seed);
      for (int64_t s = 0; s < 6; ++s) resumed.push_back(t.train_step(s).losses["total"]);
      // Checkpoint records the step count the trainer would have after these steps.
      std::filesystem::create_directories(dir / "b");
      t.save_checkpoint(dir / "b" / "checkpoint.pt");
    }
    {
      train::Trainer t(cfg, ds, text, dir / "b");
      torch::manual_seed(999);  // must not matter: the checkpoint restores the generator
      t.load_checkpoint(dir / "b" / "checkpoint.pt");
      for (int64_t s = 6; s < 12; ++s) resumed.push_back(t.train_step(s).losses["total"]);
    }
    ASSERT_EQ(full.size(), resumed.size());
    for (size_t i = 0; i < full.size(); ++i) EXPECT_EQ(full[i], resumed[i]) << method << " step " << i;
    // Training moved the loss.
    EXPECT_NE(full.front(), full.back()) << method;
  }
}

// The moving average of the weights (ema_decay): by hand from the parameters after each step,
// carried through a checkpoint, and what validation and the model file use.
TEST(Trainer, MovingAverageOfTheWeights) {
  const auto ds = synthetic_dataset();
  auto text = std::make_shared<text::CachedTextEncoder>(std::make_shared<test::WordHashEncoder>());
  test::TempDir dir;
  auto cfg = tiny("teach");
  cfg.ema_decay = 0.5;
  train::Trainer t(cfg, ds, text, dir / "a");
  torch::manual_seed(cfg.seed);
  std::vector<at::Tensor> expect;
  for (const auto& p : t.model()->parameters()) expect.push_back(p.detach().clone());
  for (int64_t s = 0; s < 3; ++s) {
    t.train_step(s);
    const double d = std::min(0.5, double(1 + s) / double(10 + s));  // 0.1, 2/11, 0.25
    const auto params = t.model()->parameters();
    for (size_t i = 0; i < params.size(); ++i) expect[i] = d * expect[i] + (1 - d) * params[i].detach();
  }
  ASSERT_EQ(t.ema().size(), expect.size());
  for (size_t i = 0; i < expect.size(); ++i) EXPECT_TRUE(torch::allclose(t.ema()[i], expect[i], 1e-6, 1e-7)) << i;
  EXPECT_FALSE(torch::equal(t.ema()[0], t.model()->parameters()[0]));
  // Validation swaps the average in and the parameters back.
  const auto before = t.model()->parameters()[0].detach().clone();
  const auto with_ema = t.validate();
  EXPECT_TRUE(torch::equal(before, t.model()->parameters()[0]));
  auto plain_cfg = cfg;
  plain_cfg.ema_decay = 0;
  train::Trainer plain(plain_cfg, ds, text, dir / "p");
  {
    torch::NoGradGuard g;
    const auto params = plain.model()->parameters();
    for (size_t i = 0; i < params.size(); ++i) params[i].copy_(t.ema()[i]);
  }
  EXPECT_EQ(with_ema.at("val_total"), plain.validate().at("val_total"));
  EXPECT_TRUE(plain.ema().empty());
  // A checkpoint carries it.
  std::filesystem::create_directories(dir / "a");
  t.save_checkpoint(dir / "a" / "checkpoint.pt");
  train::Trainer r(cfg, ds, text, dir / "a");
  r.load_checkpoint(dir / "a" / "checkpoint.pt");
  for (size_t i = 0; i < expect.size(); ++i) EXPECT_TRUE(torch::equal(r.ema()[i], t.ema()[i])) << i;
  // The model file holds the average.
  cfg.steps = 4;
  { train::Trainer(cfg, ds, text, dir / "run").run(false, false); }
  auto m = model::load_model_file(dir / "run" / "model.safetensors");
  const auto saved = m->parameters();
  train::Trainer again(cfg, ds, text, dir / "again");
  torch::manual_seed(cfg.seed);
  for (int64_t s = 0; s < 4; ++s) again.train_step(s);
  ASSERT_EQ(saved.size(), again.ema().size());
  for (size_t i = 0; i < saved.size(); ++i) EXPECT_TRUE(torch::equal(saved[i], again.ema()[i])) << i;
  EXPECT_THROW(train::TrainConfig::from_json({{"ema_decay", 1.0}}), Error);
}

TEST(Trainer, RunWritesLogCheckpointAndModelAndResumes) {
  const auto ds = synthetic_dataset();
  auto text = std::make_shared<text::CachedTextEncoder>(std::make_shared<test::WordHashEncoder>());
  test::TempDir dir;
  auto cfg = tiny("teach");
  { train::Trainer(cfg, ds, text, dir / "full").run(false, false); }
  // A run stopped at step 6 (checkpoint_every = 6), then resumed to 12.
  auto half = cfg;
  half.steps = 6;
  { train::Trainer(half, ds, text, dir / "cut").run(false, false); }
  { train::Trainer(cfg, ds, text, dir / "cut").run(true, false); }
  auto lines = [](const std::filesystem::path& p) {
    std::vector<nlohmann::json> v;
    std::ifstream in(p);
    for (std::string l; std::getline(in, l);) v.push_back(nlohmann::json::parse(l));
    return v;
  };
  auto a = lines(dir / "full" / "metrics.jsonl"), b = lines(dir / "cut" / "metrics.jsonl");
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    a[i].erase("seconds"), b[i].erase("seconds");
    EXPECT_EQ(a[i], b[i]) << i;
  }
  formats::ModelMeta meta;
  auto m = model::load_model_file(dir / "full" / "model.safetensors", &meta);
  EXPECT_EQ(meta.train["step"], 12);
  EXPECT_EQ(meta.config.method, Method::teach);
  EXPECT_EQ(meta.text_encoder.name, "word-hash");
  EXPECT_EQ(meta.feat_mean, ds.mean);
  EXPECT_EQ(m->cfg.latent_dim, 16);
}

TEST(Trainer, RefusesBadCheckpoints) {
  const auto ds = synthetic_dataset();
  auto text = std::make_shared<text::CachedTextEncoder>(std::make_shared<test::WordHashEncoder>());
  test::TempDir dir;
  auto cfg = tiny("teach");
  train::Trainer t(cfg, ds, text, dir.path());
  t.save_checkpoint(dir / "ok.pt");
  const std::string bytes = test::read_text(dir / "ok.pt");
  test::write_text(dir / "trunc.pt", bytes.substr(0, bytes.size() / 3));
  EXPECT_THROW(t.load_checkpoint(dir / "trunc.pt"), Error);
  test::write_text(dir / "junk.pt", "not a checkpoint at all");
  EXPECT_THROW(t.load_checkpoint(dir / "junk.pt"), Error);
  auto other = cfg;
  other.model.latent_dim = 32;
  train::Trainer t2(other, ds, text, dir.path());
  try {
    t2.load_checkpoint(dir / "ok.pt");
    ADD_FAILURE() << "a checkpoint of another config was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("config differs"), std::string::npos) << e.what();
  }
  EXPECT_THROW(model::load_model_file(dir / "ok.pt"), Error);  // a checkpoint is not a model file
  EXPECT_THROW(t.run(true, false), Error);                     // --resume without a checkpoint in the folder
}

// Pair weights (teach prepare --segments) make the draws weighted, seeded per step; paraphrases
// (paraphrase_share) replace a drawn text by one of its training paraphrases, never in
// validation, and enter the model's vocabulary.
TEST(Trainer, WeightedDrawsAndParaphrases) {
  auto ds = synthetic_dataset();
  auto text = std::make_shared<text::CachedTextEncoder>(std::make_shared<test::WordHashEncoder>());
  test::TempDir dir;
  auto cfg = tiny("teach");
  cfg.batch_size = 64;
  // Weights of 1 everywhere keep the seeded permutation per epoch: each epoch draws every pair once.
  {
    train::Trainer t(cfg, ds, text, dir / "u");
    std::map<std::string, int> n;
    for (const auto& x : t.batch_texts(0)) ++n[x];
    EXPECT_EQ(n["turn around"], 64);  // every pair's second text, one per sample
  }
  // Only the "sit down" pairs drawn: every sample's first text is that clip's.
  for (auto& p : ds.pairs) p.weight = ds.clips[size_t(p.clip)].text == "sit down" ? 1.0 : 0.0;
  ds.meta["paraphrases"] = {{"sit down", {"take a seat"}}, {"turn around", {"turn back"}}};
  cfg.paraphrase_share = 0.5;
  std::map<std::string, int> seen;
  {
    train::Trainer t(cfg, ds, text, dir / "w");
    for (int64_t s = 0; s < 3; ++s) {
      const auto batch = t.batch_texts(s);
      for (const auto& x : batch) ++seen[x];
      EXPECT_EQ(batch, t.batch_texts(s));  // a pure function of the step
    }
    const auto vocab = t.vocabulary();
    EXPECT_TRUE(std::any_of(vocab.begin(), vocab.end(),
                            [](const auto& e) { return e.text == "take a seat" && e.paraphrase_of == "sit down"; }));
  }
  EXPECT_EQ(seen.count("walk forward"), 0u);
  EXPECT_GT(seen["sit down"], 20);
  EXPECT_GT(seen["take a seat"], 20);
  EXPECT_GT(seen["turn back"], 20);
  EXPECT_GT(seen["turn around"], 20);
  // paraphrase_share without paraphrases in the dataset is refused.
  ds.meta.erase("paraphrases");
  try {
    train::Trainer t(cfg, ds, text, dir / "x");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no paraphrases"), std::string::npos) << e.what();
  }
}
