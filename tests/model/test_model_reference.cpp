// The C++ TEACH / TEMOS modules and training loss against an independent torch.nn reference
// (tests/ref/teach_model_ref.py, DEFINITIONS §4-§5, parameter names of the released modules), in
// float64: encoder distributions, decoder outputs, every loss term and every parameter
// gradient. Plus a small overfit run: the training loss must be able to go down.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "teach/core/error.h"
#include "teach/formats/npy.h"
#include "teach_train/model/losses.h"
#include "teach_train/model/teach_model.h"
#include "test_util.h"

using namespace teach::formats;

using teach::formats::NpyArray;
using teach::formats::NpyMap;
using namespace teach::model;

namespace {

NpyArray f8(const at::Tensor& t) {
  auto c = t.detach().to(torch::kCPU, torch::kFloat64).contiguous();
  std::vector<int64_t> shape(c.sizes().begin(), c.sizes().end());
  return NpyArray::from_f8(shape, std::span<const double>(c.data_ptr<double>(), static_cast<size_t>(c.numel())));
}

NpyArray u1(const at::Tensor& mask) {
  auto c = mask.to(torch::kCPU, torch::kUInt8).contiguous();
  std::vector<int64_t> shape(c.sizes().begin(), c.sizes().end());
  return NpyArray::from_u1(shape, std::span<const uint8_t>(c.data_ptr<uint8_t>(), static_cast<size_t>(c.numel())));
}

NpyArray i8(const std::vector<int64_t>& v) { return NpyArray::from_i8({static_cast<int64_t>(v.size())}, v); }
NpyArray i8_scalar(int64_t v) { return NpyArray::from_i8({}, std::span<const int64_t>(&v, 1)); }
NpyArray f8_scalar(double v) { return NpyArray::from_f8({}, std::span<const double>(&v, 1)); }

at::Tensor tensor_of(const NpyArray& a) {
  auto v = a.to_doubles();
  return torch::tensor(v, torch::kFloat64).reshape(a.shape);
}

at::Tensor get(const NpyMap& m, const std::string& key) {
  auto it = m.find(key);
  if (it == m.end()) throw std::runtime_error("reference output lacks " + key);
  return tensor_of(it->second);
}

// max |got - ref| / max |ref|: a normwise relative error, well defined where ref has zeros.
double rel_err(const at::Tensor& got, const at::Tensor& ref) {
  auto g = got.detach().to(torch::kFloat64);
  EXPECT_EQ(g.sizes(), ref.sizes());
  if (g.sizes() != ref.sizes()) return 1e300;
  const double scale = ref.abs().max().item<double>();
  const double diff = (g - ref).abs().max().item<double>();
  return scale > 0 ? diff / scale : diff;
}

// kind: the architecture as the reference names it ("teach" or "temos").
ModelConfig small_config(const std::string& kind) {
  ModelConfig c;
  c.method = kind == "teach" ? teach::Method::teach : teach::Method::independent;
  c.nfeats = 135;
  c.text_dim = 24;
  c.latent_dim = 32;
  c.ff_size = 64;
  c.num_layers = 2;
  c.num_heads = 4;
  c.dropout = 0.0;
  c.hist_frames = 5;
  c.motion_branch = true;
  return c;
}

void put_config(NpyMap& in, const ModelConfig& c) {
  in["cfg/kind"] = NpyArray::from_unicode({}, std::vector<std::string>{std::string(c.traits().kind)});
  in["cfg/nfeats"] = i8_scalar(c.nfeats);
  in["cfg/text_dim"] = i8_scalar(c.text_dim);
  in["cfg/latent_dim"] = i8_scalar(c.latent_dim);
  in["cfg/ff_size"] = i8_scalar(c.ff_size);
  in["cfg/num_layers"] = i8_scalar(c.num_layers);
  in["cfg/num_heads"] = i8_scalar(c.num_heads);
  in["cfg/hist_frames"] = i8_scalar(c.hist_frames);
  in["cfg/dropout"] = f8_scalar(c.dropout);
}

at::Tensor text_mask(const std::vector<int64_t>& lens, int64_t L) {
  auto m = torch::zeros({static_cast<int64_t>(lens.size()), L}, torch::kBool);
  for (size_t b = 0; b < lens.size(); ++b) m[b].slice(0, 0, lens[b]).fill_(true);
  return m;
}

// Random inputs of unequal lengths. Padded text tokens and padded motion frames hold random
// garbage on purpose: every mask has to work for the two sides to agree.
PairBatch make_batch(int64_t text_dim, int64_t nfeats, bool two_actions) {
  PairBatch b;
  const std::vector<int64_t> tl0{7, 4, 6}, tl1{3, 6, 5};
  b.text_0 = torch::randn({3, 7, text_dim}, torch::kFloat64);
  b.mask_0 = text_mask(tl0, 7);
  b.len_0 = {9, 12, 6};  // each >= P = 5; the past of each sample ends at its own length
  b.motion_0 = torch::randn({3, 12, nfeats}, torch::kFloat64);
  if (two_actions) {
    b.text_1 = torch::randn({3, 6, text_dim}, torch::kFloat64);
    b.mask_1 = text_mask(tl1, 6);
    b.len_1 = {10, 7, 13};
    b.motion_1 = torch::randn({3, 13, nfeats}, torch::kFloat64);
  }
  return b;
}

struct Errors {
  double dist = 0, decoder = 0, loss = 0, grad = 0, total = 0;
  std::string worst_grad;
};

// Builds a small model of `kind`, writes its parameters and a batch, runs the reference and
// compares everything. `w` are the loss weights (DEFINITIONS §5 by default).
Errors compare_with_reference(const std::string& kind, const LossWeights& w, uint64_t seed) {
  torch::manual_seed(seed);
  const ModelConfig cfg = small_config(kind);
  TeachModel model(cfg);
  model->to(torch::kFloat64);
  {
    // Move every parameter off its initial value (zero biases, unit LayerNorm weights) so
    // that a parameter the forward pass ignores cannot go unnoticed.
    torch::NoGradGuard ng;
    for (auto& p : model->parameters()) p.add_(0.1 * torch::randn_like(p));
  }
  const bool teach = cfg.traits().past_conditioned;
  PairBatch batch = make_batch(cfg.text_dim, cfg.nfeats, teach);
  const int64_t B = batch.motion_0.size(0), D = cfg.latent_dim;
  std::vector<std::string> eps_names = teach ? std::vector<std::string>{"text_0", "text_1", "motion_0", "motion_1"}
                                             : std::vector<std::string>{"text_0", "motion_0"};
  std::map<std::string, at::Tensor> eps;
  for (const auto& n : eps_names) eps[n] = torch::randn({B, D}, torch::kFloat64);

  NpyMap in;
  put_config(in, cfg);
  in["cfg/w_recons"] = f8_scalar(w.recons);
  in["cfg/w_kl"] = f8_scalar(w.kl);
  in["cfg/w_latent"] = f8_scalar(w.latent);
  in["cfg/w_recons_text"] = f8_scalar(w.recons_text);
  in["cfg/w_velocity"] = f8_scalar(w.velocity);
  std::set<std::string> cpp_names;
  for (const auto& kv : model->named_parameters()) {
    cpp_names.insert(kv.key());
    in["param/" + kv.key()] = f8(kv.value());
  }
  in["text_0"] = f8(batch.text_0);
  in["mask_0"] = u1(batch.mask_0);
  in["motion_0"] = f8(batch.motion_0);
  in["len_0"] = i8(batch.len_0);
  if (teach) {
    in["text_1"] = f8(batch.text_1);
    in["mask_1"] = u1(batch.mask_1);
    in["motion_1"] = f8(batch.motion_1);
    in["len_1"] = i8(batch.len_1);
  }
  for (const auto& [n, e] : eps) in["eps/" + n] = f8(e);

  teach::test::TempDir tmp;
  teach::formats::write_npz(tmp / "in.npz", in, false);
  teach::test::run_python("tests/ref/teach_model_ref.py",
                          "run " + (tmp / "in.npz").string() + " " + (tmp / "out.npz").string());
  const NpyMap ref = teach::formats::load_npz(tmp / "out.npz");

  Errors e;
  // 1. The name mapping: the same parameter set on both sides, the same shapes.
  auto ref_names_v = ref.at("param_names").to_strings();
  std::set<std::string> ref_names(ref_names_v.begin(), ref_names_v.end());
  EXPECT_EQ(cpp_names, ref_names) << kind << ": C++ and released parameter names differ";
  auto errors = ref.at("param_errors").to_strings();
  for (const auto& msg : errors) ADD_FAILURE() << kind << ": " << msg;
  if (cpp_names != ref_names || !errors.empty()) {
    e.dist = e.decoder = e.loss = e.grad = 1e300;
    return e;
  }

  // 2. Modules, called through their public API, the way DEFINITIONS §5 chains them.
  const int64_t P = cfg.hist_frames;
  auto check = [&](double& acc, const at::Tensor& got, const std::string& key) {
    const double r = rel_err(got, get(ref, key));
    EXPECT_LT(r, 1e-5) << kind << " " << key;
    acc = std::max(acc, r);
  };
  {
    torch::NoGradGuard ng;
    std::vector<int> actions = teach ? std::vector<int>{0, 1} : std::vector<int>{0};
    at::Tensor out_text_0;
    for (int i : actions) {
      const std::string s = std::to_string(i);
      const auto& text = i == 0 ? batch.text_0 : batch.text_1;
      const auto& mask = i == 0 ? batch.mask_0 : batch.mask_1;
      const auto& motion = i == 0 ? batch.motion_0 : batch.motion_1;
      const auto& len = i == 0 ? batch.len_0 : batch.len_1;
      at::Tensor past;
      if (i == 1) {
        std::vector<at::Tensor> rows;
        for (int64_t b = 0; b < B; ++b) rows.push_back(out_text_0[b].slice(0, batch.len_0[b] - P, batch.len_0[b]));
        past = torch::stack(rows);
        check(e.decoder, past, "past_1");
      }
      Distribution qt = model->textencoder->forward(text, mask, past);
      Distribution qm = model->motionencoder->forward(motion, len);
      check(e.dist, qt.mu, "text_" + s + "/mu");
      check(e.dist, qt.logvar, "text_" + s + "/logvar");
      check(e.dist, qm.mu, "motion_" + s + "/mu");
      check(e.dist, qm.logvar, "motion_" + s + "/logvar");
      auto zt = qt.sample(eps["text_" + s]);
      auto zm = qm.sample(eps["motion_" + s]);
      check(e.dist, zt, "z/text_" + s);
      check(e.dist, zm, "z/motion_" + s);
      auto xt = model->motiondecoder->forward(zt, len);
      auto xm = model->motiondecoder->forward(zm, len);
      check(e.decoder, xt, "out/text_" + s);
      check(e.decoder, xm, "out/motion_" + s);
      if (i == 0) out_text_0 = xt;
    }
  }

  // 3. The loss, noise drawn in the documented order, and its gradient.
  size_t drawn = 0;
  NoiseFn noise = [&](int64_t b, int64_t d) {
    EXPECT_EQ(b, B);
    EXPECT_EQ(d, D);
    if (drawn >= eps_names.size()) throw std::runtime_error("training_losses drew more noise than expected");
    return eps[eps_names[drawn++]];
  };
  model->zero_grad();
  BranchOutputs branches;
  auto losses = training_losses(model, batch, noise, w, &branches);
  EXPECT_EQ(drawn, eps_names.size()) << kind << ": noise draws";
  // What it hands out per branch is the reference's.
  EXPECT_EQ(branches.decoded.size(), teach ? 4u : 2u) << kind;
  EXPECT_EQ(branches.encoded.size(), branches.decoded.size()) << kind;
  for (const auto& [name, x] : branches.decoded) check(e.decoder, x.detach(), "out/" + name);
  for (const auto& [name, q] : branches.encoded) {
    check(e.dist, q.mu.detach(), name + "/mu");
    check(e.dist, q.logvar.detach(), name + "/logvar");
  }
  std::set<std::string> cpp_terms, ref_terms;
  for (const auto& [k, v] : losses) cpp_terms.insert(k);
  for (const auto& [k, v] : ref)
    if (k.rfind("loss/", 0) == 0) ref_terms.insert(k.substr(5));
  EXPECT_EQ(cpp_terms, ref_terms) << kind << ": loss term names";
  for (const auto& k : ref_terms) {
    if (!losses.count(k)) continue;
    check(k == "total" ? e.total : e.loss, losses.at(k), "loss/" + k);
  }
  losses.at("total").backward();
  for (const auto& kv : model->named_parameters()) {
    auto g = kv.value().grad();
    if (!g.defined()) g = torch::zeros_like(kv.value());
    const double r = rel_err(g, get(ref, "grad/" + kv.key()));
    EXPECT_LT(r, 1e-5) << kind << " grad/" << kv.key();
    if (r >= e.grad) {
      e.grad = r;
      e.worst_grad = kv.key();
    }
  }
  std::printf(
      "[reference] %s w=(%g,%g,%g,%g,%g): max rel err  distributions %.2e  decoder %.2e  terms %.2e  total %.2e"
      "  gradients %.2e (%s), %zu parameters\n",
      kind.c_str(), w.recons, w.kl, w.latent, w.recons_text, w.velocity, e.dist, e.decoder, e.loss, e.total, e.grad,
      e.worst_grad.c_str(), cpp_names.size());
  return e;
}

}  // namespace

TEST(ModelReference, TeachMatchesPythonReference) {
  auto e = compare_with_reference("teach", LossWeights{}, 1);
  EXPECT_LT(e.grad, 1e-5);
}

TEST(ModelReference, TemosMatchesPythonReference) {
  auto e = compare_with_reference("temos", LossWeights{}, 2);
  EXPECT_LT(e.grad, 1e-5);
}

// With the 1e-5 weights of DEFINITIONS §5 the KL and latent terms hardly reach the gradients; weights of
// order one make the gradient comparison see those paths too.
TEST(ModelReference, TeachGradientsWithHeavyKlAndLatentWeights) {
  auto e = compare_with_reference("teach", LossWeights{1.0, 0.5, 0.25}, 3);
  EXPECT_LT(e.grad, 1e-5);
}

TEST(ModelReference, TemosGradientsWithHeavyKlAndLatentWeights) {
  auto e = compare_with_reference("temos", LossWeights{1.0, 0.5, 0.25}, 4);
  EXPECT_LT(e.grad, 1e-5);
}

// The text branch's reconstruction weighed down (train config text_recons_weight): the total and
// every gradient still match, so the weight reaches the text encoder and decoder paths as documented.
TEST(ModelReference, TeachWithTheTextReconstructionWeighedDown) {
  auto e = compare_with_reference("teach", LossWeights{1.0, 0.5, 0.25, 0.1}, 5);
  EXPECT_LT(e.grad, 1e-5);
}

// The loss on frame differences (train config velocity_weight): its terms appear, and the total
// and every gradient match the reference's, for both methods.
TEST(ModelReference, TeachWithTheVelocityLoss) {
  auto e = compare_with_reference("teach", LossWeights{1.0, 1e-5, 1e-5, 1.0, 0.5}, 6);
  EXPECT_LT(e.grad, 1e-5);
}

TEST(ModelReference, TemosWithTheVelocityLoss) {
  auto e = compare_with_reference("temos", LossWeights{1.0, 1e-5, 1e-5, 1.0, 0.5}, 7);
  EXPECT_LT(e.grad, 1e-5);
}

// Velocity loss by hand: a prediction that holds still against a target moving by 0.5 per frame
// in one of 135 channels costs smooth L1 (0.5^2 / 2) / 135 per difference; padding is ignored.
TEST(Losses, VelocityLossComparesFrameDifferences) {
  auto target = torch::zeros({1, 5, 135});
  for (int64_t t = 0; t < 4; ++t) target[0][t][3] = 0.5 * static_cast<double>(t);
  target[0][4][3] = 100.0;  // beyond the length
  const auto still = torch::full({1, 5, 135}, 7.0);
  EXPECT_NEAR(masked_velocity_l1(still, target, {4}).item<double>(), 0.125 / 135, 1e-7);
  EXPECT_NEAR(masked_velocity_l1(target + 3.0, target, {4}).item<double>(), 0.0, 1e-7);  // offsets do not count
  EXPECT_THROW(masked_velocity_l1(still, target, {1}), teach::Error);
  EXPECT_THROW(masked_velocity_l1(still, torch::zeros({1, 4, 135}), {4}), teach::Error);
}

// Joint amplitude by hand: one of the 126 joint-rotation channels alternates +-1 over a
// sequence's frames (std 1), the root channels move but do not count, padding is ignored.
TEST(Losses, JointAmplitudeIsTheMeanTemporalStdOfTheJointChannels) {
  auto x = torch::zeros({2, 6, 135});
  for (int64_t t = 0; t < 6; ++t) {
    x[0][t][9] = t % 2 ? 1.0 : -1.0;
    x[0][t][1] = 5.0 * static_cast<double>(t);           // root velocity: not a joint
    x[1][t][20] = t < 4 ? (t % 2 ? 2.0 : -2.0) : 100.0;  // std 2 over its 4 frames; the rest is padding
  }
  EXPECT_NEAR(masked_joint_amplitude(x, {6, 4}).item<double>(), (1.0 / 126 + 2.0 / 126) / 2, 1e-6);
  EXPECT_NEAR(masked_joint_amplitude(torch::ones({1, 5, 135}), {5}).item<double>(), 0.0, 1e-7);
  EXPECT_THROW(masked_joint_amplitude(x, {6}), teach::Error);
  EXPECT_THROW(masked_joint_amplitude(x, {6, 1}), teach::Error);
}

// The paper configuration (d 256, ff 1024, 6 layers, 4 heads) has the released shapes for
// every parameter; text_dim 768 is the released DistilBERT width (ours is 512). The counts
// printed are those of docs/MODEL_PARAMETERS.md.
TEST(ModelReference, PaperConfigurationShapes) {
  const std::vector<std::pair<std::string, int64_t>> configs{{"teach", 768}, {"temos", 512}};
  for (const auto& [kind, text_dim] : configs) {
    {
      ModelConfig cfg;
      cfg.method = kind == "teach" ? teach::Method::teach : teach::Method::independent;
      cfg.text_dim = text_dim;
      TeachModel model(cfg);
      NpyMap in;
      put_config(in, cfg);
      teach::test::TempDir tmp;
      teach::formats::write_npz(tmp / "cfg.npz", in, false);
      teach::test::run_python("tests/ref/teach_model_ref.py",
                              "shapes " + (tmp / "cfg.npz").string() + " " + (tmp / "shapes.npz").string());
      const NpyMap ref = teach::formats::load_npz(tmp / "shapes.npz");
      auto names = ref.at("param_names").to_strings();
      std::set<std::string> ref_names(names.begin(), names.end()), cpp_names;
      int64_t count = 0;
      for (const auto& kv : model->named_parameters()) {
        cpp_names.insert(kv.key());
        count += kv.value().numel();
        auto it = ref.find("shape/" + kv.key());
        if (it == ref.end()) continue;
        std::vector<int64_t> shape(kv.value().sizes().begin(), kv.value().sizes().end());
        EXPECT_EQ(shape, it->second.to_int64s()) << kind << " " << kv.key();
      }
      EXPECT_EQ(cpp_names, ref_names) << kind << " text_dim " << text_dim;
      EXPECT_EQ(count, kind == "teach" ? 16100231 : 15999623) << kind << ": the total in docs/MODEL_PARAMETERS.md";
      std::printf("[shapes] %s text_dim %ld: %zu tensors, %ld parameters\n", kind.c_str(), static_cast<long>(text_dim),
                  cpp_names.size(), static_cast<long>(count));
    }
  }
}

// A tiny float32 model trained with AdamW (lr 1e-3) on 4 fixed pairs, the real sampling noise
// on, must drive the total loss below 5% of its initial value within 600 steps (measured:
// 1.662 -> 10% at step 333, 5% at step 426, 0.6% at step 1000; about 8 ms a step).
TEST(Overfit, TinyTeachMemorizesFourPairs) {
  torch::manual_seed(7);
  ModelConfig cfg = small_config("teach");
  TeachModel model(cfg);
  model->train();
  const int64_t F = cfg.nfeats;
  // Smooth random "motions" (normalized features are smooth in time): per pair, per feature a
  // sinusoid of random amplitude, phase and frequency (0.2..1 Hz at 30 fps) plus an offset.
  auto smooth_motion = [&](int64_t B, int64_t T) {
    auto t = torch::arange(T, torch::kFloat32).reshape({1, T, 1});
    auto amp = 0.8 * torch::randn({B, 1, F});
    auto freq = 0.2 + 0.8 * torch::rand({B, 1, F});
    auto phase = 6.2831853 * torch::rand({B, 1, F});
    auto offset = 0.5 * torch::randn({B, 1, F});
    return amp * torch::sin(6.2831853 * freq * t / 30.0 + phase) + offset;
  };
  PairBatch b;
  b.text_0 = torch::randn({4, 6, cfg.text_dim});
  b.mask_0 = text_mask({6, 4, 5, 3}, 6);
  b.text_1 = torch::randn({4, 5, cfg.text_dim});
  b.mask_1 = text_mask({5, 5, 2, 4}, 5);
  b.len_0 = {20, 16, 24, 18};
  b.len_1 = {22, 18, 16, 24};
  b.motion_0 = smooth_motion(4, 24);
  b.motion_1 = smooth_motion(4, 24);
  for (int64_t i = 0; i < 4; ++i) {  // zero padding, as the collate function pads
    b.motion_0[i].slice(0, b.len_0[i]).zero_();
    b.motion_1[i].slice(0, b.len_1[i]).zero_();
  }

  torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(1e-3));
  NoiseFn noise = default_noise(torch::kFloat32);
  const int max_steps = 600;
  const auto start = std::chrono::steady_clock::now();
  double initial = 0, last = 0;
  int reached = -1;
  std::string curve;
  for (int step = 0; step < max_steps; ++step) {
    opt.zero_grad();
    auto losses = training_losses(model, b, noise);
    auto total = losses.at("total");
    last = total.item<double>();
    if (step == 0) initial = last;
    if (step % 25 == 0) curve += " " + std::to_string(step) + ":" + std::to_string(last);
    if (last < 0.05 * initial) {
      reached = step;
      break;
    }
    total.backward();
    opt.step();
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[overfit] initial %.4f, final %.4f (%.1f%%), below 5%% at step %d, %.1f s; curve%s\n", initial, last,
              100 * last / initial, reached, secs, curve.c_str());
  EXPECT_GE(reached, 0) << "total loss " << last << " after " << max_steps << " steps, initial " << initial;
}
