// Text encoder speed: Universal Sentence Encoder Lite sentence embeddings per second, uncached,
// at batch 1 and 64, on 2 torch threads (TEACH_THREADS overrides). Needs the model from
// scripts/setup.sh (or TEACH_USE_DIR). Run: build/bench/bench_text
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "teach/core/error.h"
#include "teach/text/use_lite.h"

namespace {

// Motion-like instructions of typical BABEL length, varied so no two batches are identical.
std::vector<std::string> texts(size_t n, size_t offset) {
  static const char* verbs[] = {"walks", "runs", "jumps", "turns", "kicks", "waves", "sits down", "stands up"};
  static const char* how[] = {"forward", "to the left", "slowly", "twice", "with the right hand", "in place"};
  std::vector<std::string> out;
  for (size_t i = 0; i < n; ++i) {
    const size_t k = i + offset;
    out.push_back("a person " + std::string(verbs[k % 8]) + " " + how[(k / 8) % 6] + " then " + verbs[(k / 48) % 8]);
  }
  return out;
}

teach::text::UseLiteEncoder* encoder(benchmark::State& state) {
  static std::unique_ptr<teach::text::UseLiteEncoder> enc;
  static std::string error;
  if (!enc && error.empty()) {
    try {
      enc = std::make_unique<teach::text::UseLiteEncoder>();
    } catch (const teach::Error& e) {
      error = e.what();
    }
  }
  if (!enc) state.SkipWithError(error.c_str());
  return enc.get();
}

void BM_UseLiteEmbed(benchmark::State& state) {
  const int threads = std::getenv("TEACH_THREADS") ? std::atoi(std::getenv("TEACH_THREADS")) : 2;
  torch::set_num_threads(threads > 0 ? threads : 2);
  auto* enc = encoder(state);
  if (!enc) return;
  const size_t batch = static_cast<size_t>(state.range(0));
  std::vector<std::vector<std::string>> batches;
  for (size_t i = 0; i < 16; ++i) batches.push_back(texts(batch, i * batch));
  size_t i = 0;
  for (auto _ : state) {
    auto s = enc->embed(batches[i++ % batches.size()]);
    benchmark::DoNotOptimize(s.data_ptr());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * batch));
  state.counters["threads"] = torch::get_num_threads();
}
BENCHMARK(BM_UseLiteEmbed)->Arg(1)->Arg(64)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
