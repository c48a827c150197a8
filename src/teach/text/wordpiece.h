// The uncased BERT tokenizer of DistilBERT (distilbert-base-uncased), re-implemented to give the
// ids of the fast tokenizer TEACH's released code loads (transformers' AutoTokenizer: the Rust
// `tokenizers` BertNormalizer, BertPreTokenizer, WordPiece and the [CLS]/[SEP] template):
//   1. clean: NUL, U+FFFD and control characters (general category C*, except tab, newline and
//      carriage return) dropped; White_Space characters become a space;
//   2. each CJK ideograph (the BERT ranges) gets a space on both sides;
//   3. accents stripped: NFD, then the non-spacing marks (Mn) dropped;
//   4. lower-cased, code point by code point (simple case mapping);
//   5. split at White_Space (dropped) and at punctuation (ASCII punctuation or category P*,
//      each one a word of its own);
//   6. each word greedily by the longest vocabulary piece from its start, continuations
//      prefixed "##"; a word with a position no piece covers, or of more than 100 code points,
//      is one [UNK];
//   7. [CLS] words [SEP], cut to the model's max length (the word pieces cut, [SEP] kept).
// Unicode data from ICU. No torch here.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace teach::text {

class WordPieceTokenizer {
 public:
  static constexpr int kMaxWordChars = 100;

  // vocab.txt: one piece per line, the line number (from 0) its id; it must hold [UNK], [CLS]
  // and [SEP]. Throws teach::Error.
  static WordPieceTokenizer load(const std::filesystem::path& vocab_txt);
  WordPieceTokenizer(std::vector<std::string> pieces, const std::string& where);

  // [CLS] pieces [SEP], at most max_len ids (>= 2). Throws teach::Error on invalid UTF-8.
  std::vector<int32_t> encode(std::string_view utf8, int64_t max_len) const;
  // Steps 1-5: the words, in UTF-8.
  static std::vector<std::string> basic_tokens(std::string_view utf8);
  // Step 6 on one word.
  void word_pieces(const std::u32string& word, std::vector<int32_t>* out) const;

  const std::string& piece(int32_t id) const { return pieces_.at(size_t(id)); }
  size_t vocab_size() const { return pieces_.size(); }
  int32_t unk_id() const { return unk_; }

 private:
  int32_t id_of(const std::string& piece) const;  // -1 when absent
  std::vector<std::string> pieces_;
  std::unordered_map<std::string, int32_t> ids_;
  int32_t unk_ = -1, cls_ = -1, sep_ = -1;
};

}  // namespace teach::text
