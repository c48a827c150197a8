// The torch-free core: generation latency by stage and the decoder alone, one case per process
// (so that its peak RSS is its own). bench/run.sh drives it.
//
//   bench_core gen     --model FILE --k K [--frames 60] [--runs N] [--synthetic-text] [--threads N]
//   bench_core decoder --model FILE --frames T [--runs N] [--threads N]
//   bench_core session --model FILE --k K [--frames 60] [--runs N] [--synthetic-text] [--threads N]
//     (the time of one append to a session that holds K actions already)
//
// Prints one JSON object. --synthetic-text replaces the sentence encoder by fixed random token
// features (8 tokens), the input the LibTorch and PyTorch timings get too.
#include <unistd.h>
#include <cstdio>
#include <filesystem>

#include "bench_util.h"
#include "teach/core/random.h"
#include "teach/generate/generator.h"
#include "teach/generate/session.h"
#include "teach/infer/kernels.h"
#include "teach/io/bvh_export.h"
#include "teach/io/gltf_export.h"
#include "teach/io/result_npz.h"
#include "teach/runtime/runtime.h"

namespace {

using namespace teach;
using namespace teach::bench;

// The generator of --model over the sentence encoder, or over fixed token features with
// --synthetic-text; the encoder's cache (null when synthetic), for the cases that clear it.
std::pair<std::shared_ptr<const generate::Generator>, text::CachedTextEncoder*> bench_generator(
    const std::map<std::string, std::string>& a) {
  auto net = std::make_shared<infer::TeachNet>(formats::read_model_file(a.at("model")), a.at("model"));
  std::shared_ptr<text::TextEncoder> txt =
      a.count("synthetic-text")
          ? std::shared_ptr<text::TextEncoder>(std::make_shared<SyntheticText>(net->meta().text_encoder))
          : text::make_default_text_encoder();
  auto* cached = dynamic_cast<text::CachedTextEncoder*>(txt.get());
  return {std::make_shared<const generate::Generator>(net, txt), cached};
}

int run_gen(const std::map<std::string, std::string>& a) {
  const int64_t K = std::stoll(a.at("k")), F = std::stoll(get(a, "frames", "60")),
                runs = std::stoll(get(a, "runs", "10"));
  const bool synthetic = a.count("synthetic-text");
  const int threads = std::stoi(get(a, "threads", std::to_string(default_threads())));
  const auto [gen_ptr, cached] = bench_generator(a);
  const generate::Generator& gen = *gen_ptr;
  std::vector<teach::Action> actions;
  for (const auto& t : action_texts(K)) actions.push_back({t, F});
  generate::GenerateOptions opt;
  opt.threads = threads;
  const auto dir = std::filesystem::temp_directory_path() / ("teach_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::vector<double> t_text, t_model, t_post, t_npz, t_bvh, t_glb, t_export;
  for (int64_t r = -2; r < runs; ++r) {  // two warm-up runs
    opt.seed = static_cast<uint64_t>(r + 2);
    if (cached) {
      cached->clear();
      auto t0 = Clock::now();
      for (const auto& act : actions) gen.text_encoder().encode(act.text, threads);
      if (gen.method() == Method::joint) {
        std::string joined;
        for (const auto& act : actions) joined += (joined.empty() ? "" : ", ") + act.text;
        gen.text_encoder().encode(joined, threads);
      }
      if (r >= 0) t_text.push_back(seconds_since(t0));
    }
    auto t0 = Clock::now();
    const auto parts = gen.decode_actions(actions, opt);
    const double model_s = seconds_since(t0);
    t0 = Clock::now();
    const auto result = generate::to_motion_result(gen.postprocess(parts, actions, opt), actions);
    const double post_s = seconds_since(t0);
    t0 = Clock::now();
    io::save_result_npz(dir / "r.npz", result);
    const double npz_s = seconds_since(t0);
    t0 = Clock::now();
    io::write_smpl_bvh(dir / "r.bvh", result);
    const double bvh_s = seconds_since(t0);
    t0 = Clock::now();
    io::write_glb(dir / "r.glb", result);
    const double glb_s = seconds_since(t0);
    if (r >= 0) {
      t_model.push_back(model_s), t_post.push_back(post_s);
      t_npz.push_back(npz_s), t_bvh.push_back(bvh_s), t_glb.push_back(glb_s), t_export.push_back(npz_s + bvh_s + glb_s);
    }
  }
  std::filesystem::remove_all(dir);
  nlohmann::json out = {
      {"mode", "gen"},
      {"method", std::string(to_string(gen.method()))},
      {"k", K},
      {"frames", K * F},
      {"threads", threads},
      {"kernels", infer::kernels().name},
      {"synthetic_text", synthetic},
      {"model", summary(t_model)},
      {"post", summary(t_post)},
      {"export", summary(t_export)},
      {"export_npz", summary(t_npz)},
      {"export_bvh", summary(t_bvh)},
      {"export_glb", summary(t_glb)},
      {"flops", generation_flops(gen.model_config(), gen.method(), K, F, synthetic ? kSyntheticTokens : 8)},
      {"peak_rss_mb", peak_rss_mb()}};
  if (!t_text.empty()) out["text"] = summary(t_text);
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

// The MotionDecoder alone on T frames: its FLOP/s against the GEMM peaks.
int run_decoder(const std::map<std::string, std::string>& a) {
  const int64_t T = std::stoll(a.at("frames")), runs = std::stoll(get(a, "runs", "20"));
  const int threads = std::stoi(get(a, "threads", std::to_string(default_threads())));
  infer::TeachNet net(formats::read_model_file(a.at("model")), a.at("model"));
  const auto& c = net.config();
  std::vector<float> z(size_t(c.latent_dim)), out(size_t(T * c.nfeats));
  NormalStream(1).fill(z.data(), c.latent_dim);
  infer::Workspace ws;
  std::vector<double> t;
  for (int64_t r = -3; r < runs; ++r) {
    auto t0 = Clock::now();
    net.decoder().forward(z.data(), T, out.data(), ws, threads);
    if (r >= 0) t.push_back(seconds_since(t0));
  }
  // Layer 0's self-attention block is cached per length after the first call (exact), so the
  // steady-state FLOPs leave it out; "flops_full" counts it.
  const double full = transformer_flops(c, T, true) + 2.0 * double(T) * double(c.latent_dim) * double(c.nfeats);
  const double first = (2.0 * 4 * c.latent_dim * c.latent_dim * T + 2.0 * 2 * double(T) * T * c.latent_dim);
  if (a.count("series")) {
    for (double x : t) std::fprintf(stderr, "%.2f ", x * 1e3);
    std::fprintf(stderr, "\n");
  }
  std::printf("%s\n", nlohmann::json({{"mode", "decoder"},
                                      {"frames", T},
                                      {"threads", threads},
                                      {"kernels", infer::kernels().name},
                                      {"time", summary(t)},
                                      {"flops", full - first},
                                      {"flops_full", full},
                                      {"latent_dim", c.latent_dim},
                                      {"layers", c.num_layers}})
                          .dump()
                          .c_str());
  return 0;
}

// One append of a 2 s action (F frames) to a session that already holds K actions: whether its
// time grows with K. With the real text encoder every timed action has a new text (the
// encoder's cache cleared), as when a user types it.
int run_session(const std::map<std::string, std::string>& a) {
  const int64_t K = std::stoll(a.at("k")), F = std::stoll(get(a, "frames", "60")),
                runs = std::stoll(get(a, "runs", "20"));
  const bool synthetic = a.count("synthetic-text");
  const int threads = std::stoi(get(a, "threads", std::to_string(default_threads())));
  const auto [gen, cached] = bench_generator(a);
  generate::GenerateOptions opt;
  opt.threads = threads;
  generate::Session session(gen, opt);
  const auto texts = action_texts(std::max<int64_t>(K, 1) + runs + 2);
  for (int64_t k = 0; k < K; ++k) session.append({texts[size_t(k)], F});
  std::vector<double> t;
  for (int64_t r = -2; r < runs; ++r) {
    if (cached) cached->clear();
    const auto t0 = Clock::now();
    session.append({texts[size_t(K + r + 2)], F});
    if (r >= 0) t.push_back(seconds_since(t0));
  }
  std::printf("%s\n", nlohmann::json({{"mode", "session"},
                                      {"method", std::string(to_string(gen->method()))},
                                      {"k", K},
                                      {"frames", F},
                                      {"threads", threads},
                                      {"synthetic_text", synthetic},
                                      {"append", summary(t)},
                                      {"peak_rss_mb", peak_rss_mb()}})
                          .dump()
                          .c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    teach::configure_runtime();
    if (argc < 2) throw teach::Error("usage: bench_core gen|decoder|session [--key value ...]");
    const auto a = parse_args(argc, argv, 2);
    const std::string mode = argv[1];
    if (mode == "gen") return run_gen(a);
    if (mode == "decoder") return run_decoder(a);
    if (mode == "session") return run_session(a);
    throw teach::Error("unknown mode " + mode);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_core: error: %s\n", e.what());
    return 1;
  }
}
