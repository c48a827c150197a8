// The SentencePiece-style tokenizer of Universal Sentence Encoder Lite, re-implemented to give
// the same ids as the original TensorFlow.js one (@tensorflow-models/universal-sentence-encoder
// 1.3.3, dist/tokenizer):
//   1. NFKC normalization of the whole text (ICU, as JavaScript's String.normalize uses);
//   2. a non-empty result gets a leading U+2581 "▁", and each ASCII space becomes "▁";
//   3. Viterbi over a lattice of the vocabulary pieces that start at each symbol, maximizing
//      the summed log-probabilities; a symbol where no piece starts is an unknown piece
//      (id 0, score 0);
//   4. runs of consecutive unknown ids are merged into one.
// Symbols are UTF-16 code units, as in the published build (its string-to-symbols helper,
// compiled to ES5, indexes the string), so a character outside the BMP is two symbols.
// The original's tie-breaks and quirks are kept on purpose: a later candidate wins ties, a
// running best of exactly 0 counts as "none yet" (so an unreachable position scores 0), and
// the backward pass steps back by the length of the chosen piece's text (for the unknown id,
// that of vocabulary entry 0), reading id 0 at positions no piece ends at.
// Ids are vocabulary indices; the first `reserved` entries (unknown, <s>, </s>, 3 extra ids)
// are never matched. No torch here.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace teach::text {

class UseTokenizer {
 public:
  static constexpr int kReservedSymbols = 6;
  static constexpr int32_t kUnknownId = 0;

  // vocab.json: a JSON array of [piece, log_probability] pairs (a null score counts as 0, as in
  // the original's JavaScript arithmetic); throws teach::Error.
  static UseTokenizer load(const std::filesystem::path& vocab_json);
  // Pieces in UTF-8 with their scores; throws teach::Error on invalid UTF-8 or too few entries.
  explicit UseTokenizer(const std::vector<std::pair<std::string, double>>& vocab, int reserved = kReservedSymbols);

  // Token ids of a UTF-8 text (throws teach::Error on invalid UTF-8). "" gives no ids.
  std::vector<int32_t> encode(std::string_view utf8) const;
  // The piece of an id, in UTF-8.
  const std::string& piece(int32_t id) const;
  size_t vocab_size() const { return pieces_.size(); }

  // Steps 1-2 above: the symbols (UTF-16 code units) the lattice is built on.
  static std::u16string preprocess(std::string_view utf8);

 private:
  struct Node {
    std::vector<std::pair<char16_t, int32_t>> children;  // sorted by code unit
    int32_t id = -1;                                     // piece ending here, or -1
    double score = 0;
  };
  int32_t child(int32_t node, char16_t c) const;
  int32_t add_child(int32_t node, char16_t c);

  std::vector<std::string> pieces_;  // UTF-8
  std::vector<int32_t> utf16_len_;   // JavaScript string length of each piece
  std::vector<Node> trie_;           // node 0 is the root
};

// UTF-8 -> code points / UTF-16; both throw teach::Error("invalid UTF-8 ...") on malformed input.
std::u32string utf8_to_u32(std::string_view s);
std::u16string utf8_to_u16(std::string_view s);
std::string u32_to_utf8(std::u32string_view s);

}  // namespace teach::text
