// Generation latency by stage, one training step, FLOPs and a GEMM peak: one case per process
// (so that the peak RSS it reports is the case's own). bench/run.sh drives it and makes the
// table of bench/RESULTS.md.
//
//   bench_generate gen   --model FILE | --config JSON  --k K [--runs N] [--synthetic-text]
//   bench_generate train --model FILE | --config JSON  [--batch 16] [--frames 100] [--runs N] [--dump DIR]
//   bench_generate gemm  [--n 1024]
//
// Prints one JSON object. `--synthetic-text` replaces the sentence encoder by fixed random
// token features (8 tokens), the input the PyTorch comparison (bench_torch.py) gets too, and
// `--dump DIR` writes the weights and the batch for it.
#include <sys/resource.h>

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/core/error.h"
#include "teach/data/npy.h"
#include "teach/generate/generator.h"
#include "teach/io/bvh_export.h"
#include "teach/io/gltf_export.h"
#include "teach/io/result_npz.h"
#include "teach_train/model/losses.h"
#include "teach/runtime/runtime.h"
#include "teach_train/train/trainer.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

nlohmann::json summary(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5)]; };
  return {{"median", q(0.5)}, {"p25", q(0.25)}, {"p75", q(0.75)}, {"min", v.front()}, {"max", v.back()}, {"runs", v.size()}};
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// Fixed random token features: the same input for the C++ and the PyTorch timing.
class SyntheticText final : public teach::text::TextEncoder {
 public:
  std::string name() const override { return "synthetic"; }
  int64_t dim() const override { return 512; }
  int64_t sentence_dim() const override { return 512; }
  teach::text::TextEncoding encode(const std::vector<std::string>& texts) override {
    const int64_t B = static_cast<int64_t>(texts.size());
    auto g = at::make_generator<at::CPUGeneratorImpl>(7);
    return {torch::randn({B, kTokens, 512}, g), torch::ones({B, kTokens}, torch::kBool), torch::zeros({B, 512})};
  }
  static constexpr int64_t kTokens = 8;
};

struct Loaded {
  teach::model::TeachModel model{nullptr};
  teach::generate::Method method = teach::generate::Method::teach;
  teach::features::Normalizer norm;
};

// A shipped model file, or a config with random weights and identity statistics.
Loaded load(const std::string& model_path, const std::string& config_path) {
  Loaded l;
  if (!model_path.empty()) {
    nlohmann::json meta;
    l.model = teach::train::load_model(model_path, &meta);
    const std::string m = meta.value("method", "teach");
    l.method = m == "teach" ? teach::generate::Method::teach : m == "joint" ? teach::generate::Method::joint : teach::generate::Method::independent;
    l.norm = teach::features::Normalizer(torch::tensor(meta["feat_mean"].get<std::vector<double>>(), torch::kFloat64),
                                         torch::tensor(meta["feat_std"].get<std::vector<double>>(), torch::kFloat64));
  } else {
    auto cfg = teach::train::load_train_config(config_path);
    torch::manual_seed(0);
    l.model = teach::model::TeachModel(cfg.model);
    l.method = cfg.method == "teach" ? teach::generate::Method::teach : cfg.method == "joint" ? teach::generate::Method::joint : teach::generate::Method::independent;
    l.norm = teach::features::Normalizer(torch::zeros({135}, torch::kFloat64), torch::ones({135}, torch::kFloat64));
  }
  return l;
}

// Multiply-adds x 2 of the decoder for T frames and of the text encoder for n tokens.
double transformer_flops(const teach::model::ModelConfig& c, int64_t tokens, bool decoder) {
  const double d = double(c.latent_dim), ff = double(c.ff_size), n = double(tokens), L = double(c.num_layers);
  double per_layer = n * (2 * 4 * d * d + 2 * 2 * d * ff) + 2 * 2 * n * n * d;  // projections, FF, QK^T and AV
  if (decoder) per_layer += n * 2 * 2 * d * d + 2 * 2 * d * d;                  // cross-attention: Q, out; K, V of z
  return L * per_layer;
}

double generation_flops(const teach::model::ModelConfig& c, teach::generate::Method m, int64_t k, int64_t frames, int64_t text_tokens) {
  const double d = double(c.latent_dim);
  if (m == teach::generate::Method::joint) {
    const int64_t T = k * frames, n = 2 + text_tokens * k;
    return transformer_flops(c, n, false) + transformer_flops(c, T, true) + 2.0 * T * d * 135 + 2.0 * n * 512 * d;
  }
  double f = 0;
  for (int64_t i = 0; i < k; ++i) {
    const int64_t past = (m == teach::generate::Method::teach && i > 0) ? c.hist_frames : 0;
    const int64_t n = 2 + (past ? past + 1 : 0) + text_tokens;
    f += transformer_flops(c, n, false) + (past ? transformer_flops(c, past, false) : 0) + 2.0 * n * 512 * d;
    f += transformer_flops(c, frames, true) + 2.0 * frames * d * 135;
  }
  return f;
}

int run_gen(const std::map<std::string, std::string>& a) {
  const int64_t K = std::stoll(a.at("k")), runs = std::stoll(a.count("runs") ? a.at("runs") : "10");
  const bool synthetic = a.count("synthetic-text");
  auto l = load(a.count("model") ? a.at("model") : "", a.count("config") ? a.at("config") : "");
  std::shared_ptr<teach::text::TextEncoder> text = synthetic ? std::shared_ptr<teach::text::TextEncoder>(std::make_shared<SyntheticText>())
                                                             : teach::text::make_default_text_encoder();
  auto* cached = dynamic_cast<teach::text::CachedTextEncoder*>(text.get());
  const auto cfg = l.model->cfg;
  teach::generate::Generator gen(l.model, l.method, l.norm, text);
  static const char* vocab[] = {"walk", "punch/strike", "stealthy walk", "swordplay", "dance", "jump up to grab, reach for, tiptoe",
                                "basketball - forward dribble", "playground - climb, hang, swing"};
  std::vector<teach::generate::Action> actions;
  for (int64_t i = 0; i < K; ++i) actions.push_back({vocab[i % 8] + std::string(i >= 8 ? " " + std::to_string(i / 8) : ""), 60});
  teach::generate::GenerateOptions opt;
  const auto dir = std::filesystem::temp_directory_path() / ("teach_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::vector<double> t_text, t_model, t_gen, t_export, t_npz, t_bvh, t_glb;
  for (int64_t r = -2; r < runs; ++r) {  // two warm-up runs
    opt.seed = static_cast<uint64_t>(r + 2);
    if (cached) {
      cached->clear();
      auto t0 = Clock::now();
      for (const auto& act : actions) text->encode({act.text});
      if (l.method == teach::generate::Method::joint) {
        std::string joined;
        for (const auto& act : actions) joined += (joined.empty() ? "" : ", ") + act.text;
        text->encode({joined});
      }
      if (r >= 0) t_text.push_back(seconds_since(t0));
    }
    auto t0 = Clock::now();
    gen.decode_actions(actions, opt);
    const double model_s = seconds_since(t0);
    t0 = Clock::now();
    auto result = gen.generate(actions, opt);  // the same decode again, then inversion, alignment, Slerp, FK
    const double gen_s = seconds_since(t0);
    t0 = Clock::now();
    teach::io::save_result_npz(dir / "r.npz", result);
    const double npz_s = seconds_since(t0);
    t0 = Clock::now();
    teach::io::write_smpl_bvh(dir / "r.bvh", result);
    const double bvh_s = seconds_since(t0);
    t0 = Clock::now();
    teach::io::write_glb(dir / "r.glb", result);
    const double glb_s = seconds_since(t0);
    if (r >= 0) {
      t_model.push_back(model_s), t_gen.push_back(gen_s);
      t_npz.push_back(npz_s), t_bvh.push_back(bvh_s), t_glb.push_back(glb_s), t_export.push_back(npz_s + bvh_s + glb_s);
    }
  }
  std::filesystem::remove_all(dir);
  std::vector<double> t_post;
  for (size_t i = 0; i < t_gen.size(); ++i) t_post.push_back(std::max(0.0, t_gen[i] - t_model[i]));
  nlohmann::json out = {{"mode", "gen"},
                        {"method", l.method == teach::generate::Method::joint ? "joint" : l.method == teach::generate::Method::teach ? "teach" : "independent"},
                        {"k", K},
                        {"frames", K * 60},
                        {"threads", at::get_num_threads()},
                        {"synthetic_text", synthetic},
                        {"model", summary(t_model)},
                        {"post", summary(t_post)},
                        {"export", summary(t_export)},
                        {"export_npz", summary(t_npz)},
                        {"export_bvh", summary(t_bvh)},
                        {"export_glb", summary(t_glb)},
                        {"flops", generation_flops(cfg, l.method, K, 60, synthetic ? SyntheticText::kTokens : 8)},
                        {"peak_rss_mb", peak_rss_mb()}};
  if (!t_text.empty()) out["text"] = summary(t_text);
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

int run_train(const std::map<std::string, std::string>& a) {
  const int64_t B = std::stoll(a.count("batch") ? a.at("batch") : "16"), F = std::stoll(a.count("frames") ? a.at("frames") : "100");
  const int64_t runs = std::stoll(a.count("runs") ? a.at("runs") : "10");
  auto l = load(a.count("model") ? a.at("model") : "", a.count("config") ? a.at("config") : "");
  auto& model = l.model;
  model->train();
  const bool teach_kind = model->cfg.is_teach();
  auto g = at::make_generator<at::CPUGeneratorImpl>(3);
  teach::model::PairBatch b;
  const int64_t L = SyntheticText::kTokens;
  b.text_0 = torch::randn({B, L, 512}, g), b.mask_0 = torch::ones({B, L}, torch::kBool);
  b.motion_0 = torch::randn({B, F / 2, 135}, g), b.len_0.assign(B, F / 2);
  if (teach_kind) {
    b.text_1 = torch::randn({B, L, 512}, g), b.mask_1 = torch::ones({B, L}, torch::kBool);
    b.motion_1 = torch::randn({B, F - F / 2, 135}, g), b.len_1.assign(B, F - F / 2);
  } else {
    b.motion_0 = torch::randn({B, F, 135}, g), b.len_0.assign(B, F);
  }
  if (a.count("dump")) {  // weights + batch for bench_torch.py
    teach::data::NpyMap m;
    for (const auto& kv : model->named_parameters()) {
      auto t = kv.value().detach().to(torch::kFloat32).contiguous();
      m["param/" + kv.key()] = teach::data::NpyArray::from_f4(std::vector<int64_t>(t.sizes().begin(), t.sizes().end()),
                                                              {t.data_ptr<float>(), static_cast<size_t>(t.numel())});
    }
    const auto& c = model->cfg;
    m["cfg"] = teach::data::NpyArray::from_unicode({}, std::vector<std::string>{c.to_json().dump()});
    teach::data::write_npz(std::filesystem::path(a.at("dump")) / "weights.npz", m, false);
  }
  torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(1e-4));
  auto noise = teach::model::default_noise();
  std::vector<double> t;
  for (int64_t r = -2; r < runs; ++r) {
    auto t0 = Clock::now();
    opt.zero_grad();
    auto losses = teach::model::training_losses(model, b, noise);
    losses.at("total").backward();
    opt.step();
    if (r >= 0) t.push_back(seconds_since(t0));
  }
  int64_t params = 0;
  for (const auto& p : model->parameters()) params += p.numel();
  nlohmann::json out = {{"mode", "train"}, {"kind", model->cfg.kind}, {"batch", B}, {"frames", F}, {"threads", at::get_num_threads()},
                        {"parameters", params}, {"step", summary(t)}, {"peak_rss_mb", peak_rss_mb()}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

int run_gemm(const std::map<std::string, std::string>& a) {
  nlohmann::json sizes = nlohmann::json::array();
  std::vector<std::vector<int64_t>> shapes = {{std::stoll(a.count("n") ? a.at("n") : "1024"), 1024, 1024}, {60, 256, 1024}, {60, 1024, 256}, {60, 128, 256}};
  for (const auto& s : shapes) {
    auto x = torch::randn({s[0], s[1]}), w = torch::randn({s[1], s[2]});
    const int reps = s[0] >= 512 ? 20 : 2000;
    std::vector<double> t;
    for (int r = -3; r < 10; ++r) {
      auto t0 = Clock::now();
      for (int i = 0; i < reps; ++i) at::mm(x, w);
      if (r >= 0) t.push_back(seconds_since(t0) / reps);
    }
    std::sort(t.begin(), t.end());
    sizes.push_back({{"m", s[0]}, {"k", s[1]}, {"n", s[2]}, {"gflops", 2.0 * s[0] * s[1] * s[2] / t[t.size() / 2] / 1e9}});
  }
  std::printf("%s\n", nlohmann::json({{"mode", "gemm"}, {"threads", at::get_num_threads()}, {"sizes", sizes}}).dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    teach::configure_runtime();
    if (argc < 2) throw teach::Error("usage: bench_generate gen|train|gemm [--key value ...]");
    std::map<std::string, std::string> a;
    for (int i = 2; i < argc; ++i) {
      std::string k = argv[i];
      if (k.rfind("--", 0) != 0) throw teach::Error("unexpected argument " + k);
      k = k.substr(2);
      a[k] = (i + 1 < argc && std::strncmp(argv[i + 1], "--", 2) != 0) ? argv[++i] : "1";
    }
    const std::string mode = argv[1];
    if (mode == "gen") return run_gen(a);
    if (mode == "train") return run_train(a);
    if (mode == "gemm") return run_gemm(a);
    throw teach::Error("unknown mode " + mode);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_generate: error: %s\n", e.what());
    return 1;
  }
}
