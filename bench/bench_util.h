// Shared by the benchmark programs: medians and quartiles, peak RSS, arguments, FLOP counts.
#pragma once

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/core/enums.h"
#include "teach/core/error.h"
#include "teach/core/random.h"
#include "teach/formats/model_config.h"
#include "teach/text/text_encoder.h"

namespace teach::bench {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

inline nlohmann::json summary(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5)]; };
  return {{"median", q(0.5)}, {"p25", q(0.25)},  {"p75", q(0.75)},
          {"min", v.front()}, {"max", v.back()}, {"runs", v.size()}};
}

inline double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// "--key value" / "--flag" after the mode.
inline std::map<std::string, std::string> parse_args(int argc, char** argv, int first) {
  std::map<std::string, std::string> a;
  for (int i = first; i < argc; ++i) {
    std::string k = argv[i];
    if (k.rfind("--", 0) != 0) throw Error("unexpected argument " + k);
    k = k.substr(2);
    a[k] = (i + 1 < argc && std::strncmp(argv[i + 1], "--", 2) != 0) ? argv[++i] : "1";
  }
  return a;
}

inline std::string get(const std::map<std::string, std::string>& a, const std::string& k, const std::string& def) {
  auto it = a.find(k);
  return it == a.end() ? def : it->second;
}

// Multiply-adds x 2 of a transformer stack: for n tokens (decoder: with the one-token
// cross-attention, whose memory-side projections are one row each).
inline double transformer_flops(const model::ModelConfig& c, int64_t tokens, bool decoder) {
  const double d = double(c.latent_dim), ff = double(c.ff_size), n = double(tokens), L = double(c.num_layers);
  double per_layer = n * (2 * 4 * d * d + 2 * 2 * d * ff) + 2 * 2 * n * n * d;  // projections, FF, QK^T and AV
  if (decoder) per_layer += 2 * 2 * d * d;                                      // cross-attention: V and out of z
  return L * per_layer;
}

// The model FLOPs of forward_seq for K actions of `frames` frames and `tokens` text tokens.
inline double generation_flops(const model::ModelConfig& c, Method m, int64_t k, int64_t frames, int64_t tokens) {
  const double d = double(c.latent_dim);
  if (m == Method::joint) {
    const int64_t T = k * frames, n = 2 + tokens;
    return transformer_flops(c, n, false) + transformer_flops(c, T, true) + 2.0 * T * d * 135 + 2.0 * tokens * 512 * d;
  }
  double f = 0;
  for (int64_t i = 0; i < k; ++i) {
    const int64_t past = (m == Method::teach && i > 0) ? c.hist_frames : 0;
    const int64_t n = 2 + (past ? past + 1 : 0) + tokens;
    f += transformer_flops(c, n, false) + (past ? transformer_flops(c, past, false) : 0) + 2.0 * tokens * 512 * d;
    f += transformer_flops(c, frames, true) + 2.0 * frames * d * 135;
  }
  return f;
}

// The K action texts of a generation case.
inline std::vector<std::string> action_texts(int64_t K) {
  static const char* vocab[] = {"walk",
                                "punch/strike",
                                "stealthy walk",
                                "swordplay",
                                "dance",
                                "jump up to grab, reach for, tiptoe",
                                "basketball - forward dribble",
                                "playground - climb, hang, swing"};
  std::vector<std::string> out;
  for (int64_t i = 0; i < K; ++i) out.push_back(vocab[i % 8] + std::string(i >= 8 ? " " + std::to_string(i / 8) : ""));
  return out;
}

inline constexpr int64_t kSyntheticTokens = 8;

// Fixed random token features (8 tokens, NormalStream 7) under a given encoder identity: the
// same text input for the core, LibTorch and PyTorch timings.
class SyntheticText final : public text::TextEncoder {
 public:
  explicit SyntheticText(formats::TextEncoderId id) : id_(std::move(id)) {}
  formats::TextEncoderId id() const override { return id_; }
  int64_t dim() const override { return 512; }
  int64_t sentence_dim() const override { return 512; }
  std::shared_ptr<const text::TextFeatures> encode(const std::string&, int) override {
    auto f = std::make_shared<text::TextFeatures>();
    NormalStream s(7);
    f->length = kSyntheticTokens;
    f->tokens.resize(size_t(kSyntheticTokens * 512));
    s.fill(f->tokens.data(), int64_t(f->tokens.size()));
    f->sentence.assign(512, 0.0f);
    return f;
  }

 private:
  formats::TextEncoderId id_;
};

}  // namespace teach::bench
