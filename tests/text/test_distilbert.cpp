// DistilBERT in the core against an independent Python reference (tests/ref/distilbert_ref.py,
// written from the published tokenizer and architecture): a tiny random DistilBERT (2 layers,
// width 32) in the model hub's layouts, model.safetensors and pytorch_model.bin (torch.save by
// Debian's python3-torch). The token ids of every string in tests/ref/wordpiece_strings.json
// (accents, punctuation, CJK, emoji, controls, long words, unknown pieces, empty, whitespace
// runs) must be identical, the last hidden states within 1e-5 of the float64 reference.
#include "teach/text/distilbert.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "errors.h"
#include "teach/formats/torch_archive.h"
#include "teach/text/text_encoder.h"
#include "test_util.h"

namespace teach::text {
namespace {

using test::error_of;

class DistilBertTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    test::run_python("tests/ref/distilbert_ref.py", "make " + dir_->path().string());
    test::run_python("tests/ref/distilbert_ref.py", "forward " + (dir_->path() / "safetensors").string() + " " +
                                                        strings_path().string() + " " + (*dir_ / "ref.json").string());
    ref_ = new nlohmann::json(nlohmann::json::parse(test::read_text(*dir_ / "ref.json")));
  }
  static void TearDownTestSuite() {
    delete ref_;
    delete dir_;
  }
  static std::filesystem::path strings_path() { return test::source_path("tests/ref/wordpiece_strings.json"); }
  static std::vector<std::string> strings() {
    return nlohmann::json::parse(test::read_text(strings_path())).get<std::vector<std::string>>();
  }
  static test::TempDir* dir_;
  static nlohmann::json* ref_;
};
test::TempDir* DistilBertTest::dir_ = nullptr;
nlohmann::json* DistilBertTest::ref_ = nullptr;

TEST_F(DistilBertTest, TokenizerMatchesReference) {
  const auto tok = WordPieceTokenizer::load(dir_->path() / "safetensors" / "vocab.txt");
  // Without the length cut: the reference's own tokenize command.
  const auto full = nlohmann::json::parse(test::run_python(
      "tests/ref/distilbert_ref.py",
      "tokenize " + (dir_->path() / "safetensors" / "vocab.txt").string() + " " + strings_path().string()));
  const auto s = strings();
  ASSERT_GE(s.size(), 60u);
  ASSERT_EQ(full.size(), s.size());
  int same = 0, unk = 0, cut = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const auto want = full[i].get<std::vector<int32_t>>();
    const auto got = tok.encode(s[i], 1 << 30);
    EXPECT_EQ(got, want) << "string " << i << ": " << nlohmann::json(s[i]).dump();
    same += got == want;
    unk += std::count(want.begin(), want.end(), tok.unk_id()) > 0;
    const auto want_cut = (*ref_)["ids"][i].get<std::vector<int32_t>>();
    EXPECT_EQ(tok.encode(s[i], 40), want_cut) << "string " << i << " cut to 40";
    cut += want_cut.size() < want.size();
  }
  std::printf("wordpiece: %d of %zu strings identical to the reference (%d with [UNK], %d cut to 40 tokens)\n", same,
              s.size(), unk, cut);
  EXPECT_GT(unk, 5);
  EXPECT_GE(cut, 1);
}

TEST_F(DistilBertTest, HiddenStatesMatchReference) {
  const auto s = strings();
  for (const char* layout : {"safetensors", "bin"}) {
    DistilBertEncoder enc(dir_->path() / layout);
    EXPECT_EQ(enc.id().name, "distilbert");
    EXPECT_EQ(enc.dim(), 32);
    double worst = 0;
    int64_t tokens = 0;
    for (size_t i = 0; i < s.size(); ++i) {
      const auto f = enc.encode(s[i], 1 + int(i % 3));
      const auto want = (*ref_)["hidden"][i].get<std::vector<double>>();
      ASSERT_EQ(f->tokens.size(), want.size()) << layout << " string " << i;
      ASSERT_EQ(f->length * 32, int64_t(want.size()));
      tokens += f->length;
      for (size_t j = 0; j < want.size(); ++j) worst = std::max(worst, std::abs(double(f->tokens[j]) - want[j]));
    }
    std::printf("distilbert %-11s: %zu strings, %lld tokens, hidden states max |diff| %.2e\n", layout, s.size(),
                (long long)tokens, worst);
    EXPECT_LE(worst, 1e-5) << layout;
  }
}

TEST_F(DistilBertTest, BothLayoutsGiveTheSameFeatures) {
  DistilBertEncoder a(dir_->path() / "safetensors"), b(dir_->path() / "bin");
  for (const auto& t : {"a person walks", "wave hello", ""}) {
    EXPECT_EQ(a.encode(t)->tokens, b.encode(t)->tokens) << t;
    EXPECT_EQ(a.encode(t)->sentence, b.encode(t)->sentence) << t;
  }
}

TEST_F(DistilBertTest, TheFactoryPicksItByItsConfig) {
  auto enc = make_default_text_encoder(dir_->path() / "safetensors");
  EXPECT_EQ(enc->id().name, "distilbert");
  EXPECT_EQ(enc->encode("walk")->length, 3);  // [CLS] walk [SEP]
  EXPECT_EQ(enc->sentence_dim(), 32);
}

TEST_F(DistilBertTest, BadFoldersFailInOneLine) {
  for (const auto& [kind, want] :
       std::vector<std::pair<std::string, std::string>>{{"wrong-vocab", "vocab.txt has"},
                                                        {"no-unk", "no [UNK]"},
                                                        {"missing-key", "transformer.layer.1.ffn.lin2.weight"},
                                                        {"wrong-shape", "transformer.layer.0.attention.k_lin.weight"},
                                                        {"truncated", "truncated"},
                                                        {"truncated-bin", "pytorch_model.bin"},
                                                        {"bin-not-zip", "not a zip archive"}}) {
    test::TempDir d;
    test::run_python("tests/ref/distilbert_ref.py", "make " + d.path().string() + " --break " + kind);
    const auto msg = error_of([&] { DistilBertEncoder e(d.path() / "safetensors"); });
    EXPECT_NE(msg.find(want), std::string::npos) << kind << ": " << msg;
  }
}

TEST(TorchArchive, RefusesPicklesItCannotRead) {
  EXPECT_NE(error_of([] { formats::unpickle("\x80\x02", "x"); }).find("ends early"), std::string::npos);
  EXPECT_NE(error_of([] { formats::unpickle("\x80\x02q\x05h\x06.", "x"); }).find("underflow"), std::string::npos);
  EXPECT_NE(error_of([] { formats::unpickle("\x80\x02h\x06.", "x"); }).find("never stored"), std::string::npos);
  EXPECT_NE(error_of([] { formats::unpickle("\x80\x02S'1'\n.", "x"); }).find("unsupported pickle opcode"),
            std::string::npos);
  // A tuple of an int and a nested dict, protocol 2.
  const char pickle[] =
      "\x80\x02K\x07}q\x00X\x01\x00\x00\x00"
      "aK\x02s\x86q\x01.";
  const auto v = formats::unpickle(std::string(pickle, sizeof pickle - 1), "x");
  ASSERT_EQ(v->kind, formats::PickleValue::Kind::tuple);
  ASSERT_EQ(v->items.size(), 2u);
  EXPECT_EQ(v->items[0]->i, 7);
  ASSERT_NE(v->items[1]->get("a"), nullptr);
  EXPECT_EQ(v->items[1]->get("a")->i, 2);
}

}  // namespace
}  // namespace teach::text
