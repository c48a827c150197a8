// Universal Sentence Encoder Lite in C++ against the original TensorFlow.js implementation:
// tests/ref/use_reference.mjs runs it under node (npm cache from scripts/setup.sh) on
// tests/ref/use_sentences.json; tokens must be identical, sentence embeddings within 1e-4 (max
// abs) with cosine > 0.9999, per-token features close too. Plus the TextEncoder contract:
// frozen, batched (padding does not leak), cached per unique text.
#include "teach/text/use_lite.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "teach/core/error.h"
#include "tensor_util.h"
#include "test_util.h"

namespace teach::text {
namespace {

struct Reference {
  std::vector<std::string> sentences;
  std::vector<std::vector<int32_t>> tokens;
  at::Tensor embeddings;                // [N, 512]
  std::vector<at::Tensor> features;     // [n_i, 512] each
};

class UseLiteTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto dir = UseLiteEncoder::default_model_dir();
    if (!std::filesystem::exists(dir / "model.json")) {
      setup_error_ = "model not found at " + dir.string() + ": run scripts/setup.sh";
      return;
    }
    encoder_ = new UseLiteEncoder();
  }
  static void TearDownTestSuite() {
    delete encoder_;
    encoder_ = nullptr;
  }
  void SetUp() override { ASSERT_NE(encoder_, nullptr) << setup_error_; }

  // The original's outputs, computed once per run.
  static const Reference& reference() {
    static Reference ref = [] {
      int status = 0;
      const std::string cmd = "node " + test::source_path("tests/ref/use_reference.mjs").string() + " " +
                              test::source_path("tests/ref/use_sentences.json").string() + " --features";
      const std::string out = test::run_command(cmd, &status);
      if (status != 0) throw std::runtime_error("reference failed (" + std::to_string(status) + "): " + cmd);
      const auto j = nlohmann::json::parse(out);
      Reference r;
      r.sentences = j["sentences"].get<std::vector<std::string>>();
      r.tokens = j["tokens"].get<std::vector<std::vector<int32_t>>>();
      r.embeddings = test::json_tensor(j["embeddings"], at::kFloat);
      for (const auto& f : j["features"]) r.features.push_back(test::json_tensor(f, at::kFloat).reshape({-1, 512}));
      return r;
    }();
    return ref;
  }

  static void check_tokens(const Reference& ref);
  static void check_embeddings(const Reference& ref);
  static void check_features(const Reference& ref);

  static inline UseLiteEncoder* encoder_ = nullptr;
  static inline std::string setup_error_;
};

// One test for the three comparisons: ctest runs each test in its own process, and the
// original takes ~20 s under node.
TEST_F(UseLiteTest, MatchesTheOriginal) {
  const auto& ref = reference();
  check_tokens(ref);
  check_embeddings(ref);
  check_features(ref);
}

void UseLiteTest::check_tokens(const Reference& ref) {
  ASSERT_GE(ref.sentences.size(), 30u);
  size_t same = 0;
  for (size_t i = 0; i < ref.sentences.size(); ++i) {
    const auto ids = encoder_->tokenizer().encode(ref.sentences[i]);
    EXPECT_EQ(ids, ref.tokens[i]) << "sentence " << i << ": " << ref.sentences[i];
    same += ids == ref.tokens[i];
  }
  std::cout << "[ tokens   ] identical for " << same << " / " << ref.sentences.size() << " sentences\n";
}

void UseLiteTest::check_embeddings(const Reference& ref) {
  // One batch of every sentence: padding to the longest one must not change any row.
  const at::Tensor e = encoder_->embed(ref.sentences);
  ASSERT_EQ(e.sizes(), ref.embeddings.sizes());
  const double max_diff = test::max_abs_diff(e, ref.embeddings);
  const at::Tensor cos = torch::cosine_similarity(e.to(at::kDouble), ref.embeddings.to(at::kDouble), 1);
  const double min_cos = cos.min().item<double>();
  std::cout << "[ embedding] " << ref.sentences.size() << " sentences: max abs diff " << max_diff
            << ", min cosine " << std::setprecision(12) << min_cos << " (1 - min cosine = " << 1 - min_cos
            << ")\n";
  EXPECT_LT(max_diff, 1e-4);
  EXPECT_GT(min_cos, 0.9999);
  for (int64_t i = 0; i < e.size(0); ++i)
    EXPECT_LT(test::max_abs_diff(e[i], ref.embeddings[i]), 1e-4) << "sentence " << i << ": " << ref.sentences[i];
}

void UseLiteTest::check_features(const Reference& ref) {
  const TextEncoding enc = encoder_->encode(ref.sentences);
  double worst_rel = 0, worst_cos = 1;
  for (size_t i = 0; i < ref.sentences.size(); ++i) {
    const auto& want = ref.features[i];
    const int64_t n = want.size(0);
    ASSERT_EQ(enc.mask[static_cast<int64_t>(i)].sum().item<int64_t>(), n) << ref.sentences[i];
    if (n == 0) continue;
    const at::Tensor got = enc.features[i].slice(0, 0, n);
    const double scale = want.abs().max().item<double>();
    worst_rel = std::max(worst_rel, test::max_abs_diff(got, want) / scale);
    worst_cos = std::min(worst_cos, torch::cosine_similarity(got.to(at::kDouble), want.to(at::kDouble), 1)
                                        .min()
                                        .item<double>());
  }
  std::cout << "[ features ] max abs diff / max abs value " << worst_rel << ", min token cosine "
            << std::setprecision(12) << worst_cos << "\n";
  EXPECT_LT(worst_rel, 1e-5);
  EXPECT_GT(worst_cos, 0.9999);
}

// The example (as `teach text-similarity` prints it): the paraphrase pair is far closer.
TEST_F(UseLiteTest, ParaphraseIsCloserThanUnrelated) {
  const at::Tensor e =
      encoder_->embed({"a person walks forward", "someone is walking ahead", "the stock market crashed today"});
  const at::Tensor sim = torch::matmul(e, e.t());
  const double para = sim[0][1].item<double>(), unrelated0 = sim[0][2].item<double>(),
               unrelated1 = sim[1][2].item<double>();
  EXPECT_GT(para, 0.6);
  EXPECT_GT(para - std::max(unrelated0, unrelated1), 0.4) << para << " vs " << unrelated0 << ", " << unrelated1;
}

TEST_F(UseLiteTest, ShapesMaskAndPadding) {
  const TextEncoding enc = encoder_->encode({"a person walks forward", "", "sit"});
  EXPECT_EQ(encoder_->dim(), 512);
  EXPECT_EQ(encoder_->sentence_dim(), 512);
  ASSERT_EQ(enc.features.sizes(), (std::vector<int64_t>{3, 5, 512}));
  ASSERT_EQ(enc.mask.sizes(), (std::vector<int64_t>{3, 5}));
  EXPECT_EQ(enc.mask.scalar_type(), at::kBool);
  EXPECT_TRUE(torch::equal(enc.mask.sum(1), torch::tensor({5, 0, 1}, torch::kLong)));  // "sit" is ▁sit
  // Zeros at padding, unit-norm sentences.
  EXPECT_EQ(enc.features.masked_select(~enc.mask.unsqueeze(-1)).abs().max().item<float>(), 0.0f);
  EXPECT_TENSOR_NEAR(enc.sentence.norm(2, 1), torch::ones({3}), 1e-5);
  // An empty batch, and a batch of only empty texts.
  EXPECT_EQ(encoder_->encode({}).sentence.sizes(), (std::vector<int64_t>{0, 512}));
  EXPECT_EQ(encoder_->encode({"", ""}).features.sizes(), (std::vector<int64_t>{2, 1, 512}));
}

TEST_F(UseLiteTest, ABatchRowEqualsTheTextAlone) {
  const std::vector<std::string> texts = {"jump", "a person walks in a circle and then sits down on the floor", ""};
  const TextEncoding batch = encoder_->encode(texts);
  for (size_t i = 0; i < texts.size(); ++i) {
    const TextEncoding one = encoder_->encode({texts[i]});
    const int64_t n = one.mask.sum().item<int64_t>();
    EXPECT_TENSOR_NEAR(batch.sentence[i], one.sentence[0], 1e-6);
    if (n == 0) continue;
    // Features are unnormalized (|x| up to ~10): compare relative to their scale.
    const auto f = one.features[0].slice(0, 0, n);
    EXPECT_LT(test::max_abs_diff(batch.features[i].slice(0, 0, n), f) / f.abs().max().item<double>(), 1e-5);
  }
}

TEST_F(UseLiteTest, ClipsTo128Tokens) {
  std::string s;
  for (int i = 0; i < 100; ++i) s += "hello world ";
  ASSERT_GT(encoder_->tokenizer().encode(s).size(), 128u);
  EXPECT_EQ(encoder_->max_tokens(), 128);
  const TextEncoding enc = encoder_->encode({s});
  EXPECT_EQ(enc.mask.size(1), 128);
  EXPECT_EQ(enc.mask.sum().item<int64_t>(), 128);
}

TEST_F(UseLiteTest, FrozenEvenUnderGradMode) {
  torch::AutoGradMode grad(true);
  const TextEncoding enc = encoder_->encode({"a person waves"});
  EXPECT_FALSE(enc.features.requires_grad());
  EXPECT_FALSE(enc.sentence.requires_grad());
}

TEST_F(UseLiteTest, CachePerUniqueText) {
  auto inner = std::make_shared<UseLiteEncoder>();
  CachedTextEncoder cached(inner);
  const std::vector<std::string> a = {"walk", "run", "walk", "jump forward"};
  const TextEncoding first = cached.encode(a);
  EXPECT_EQ(cached.misses(), 3u);
  EXPECT_EQ(cached.cached(), 3u);
  const TextEncoding again = cached.encode({"jump forward", "run", "walk"});
  EXPECT_EQ(cached.misses(), 3u);  // nothing new ran
  const TextEncoding direct = inner->encode(a);
  EXPECT_TENSOR_NEAR(first.sentence, direct.sentence, 1e-6);
  EXPECT_LT(test::max_abs_diff(first.features, direct.features) / direct.features.abs().max().item<double>(), 1e-5);
  EXPECT_TRUE(torch::equal(first.mask, direct.mask));
  EXPECT_TENSOR_NEAR(again.sentence[0], first.sentence[3], 0.0);
  cached.encode({"walk", "sit"});
  EXPECT_EQ(cached.misses(), 4u);
  cached.clear();
  EXPECT_EQ(cached.cached(), 0u);
}

TEST_F(UseLiteTest, BadInputIsOneLineError) {
  try {
    encoder_->encode({"ok", "bad \xFF byte"});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("invalid UTF-8"), std::string::npos);
  }
  EXPECT_THROW(encoder_->encode_ids({{1, 9000}}), Error);
}

TEST(UseLiteSetup, MissingModelSaysWhatToRun) {
  test::TempDir empty;
  try {
    UseLiteEncoder enc(empty.path());
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("scripts/setup.sh"), std::string::npos) << m;
    EXPECT_NE(m.find("TEACH_USE_DIR"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
}

TEST(UseLiteSetup, ModelDirFromEnvironment) {
  const char* old = std::getenv("TEACH_USE_DIR");
  const std::string saved = old ? old : "";
  setenv("TEACH_USE_DIR", "/some/where", 1);
  EXPECT_EQ(UseLiteEncoder::default_model_dir(), std::filesystem::path("/some/where"));
  if (old) setenv("TEACH_USE_DIR", saved.c_str(), 1);
  else unsetenv("TEACH_USE_DIR");
}

}  // namespace
}  // namespace teach::text
