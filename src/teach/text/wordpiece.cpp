#include "teach/text/wordpiece.h"

#include <unicode/normalizer2.h>
#include <unicode/uchar.h>
#include <unicode/unistr.h>

#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/text/tokenizer.h"  // utf8_to_u32, u32_to_utf8

namespace teach::text {
namespace {

bool is_control(char32_t c) {
  if (c == '\t' || c == '\n' || c == '\r') return false;
  const auto t = u_charType(UChar32(c));
  return t == U_CONTROL_CHAR || t == U_FORMAT_CHAR || t == U_UNASSIGNED || t == U_PRIVATE_USE_CHAR || t == U_SURROGATE;
}

bool is_whitespace(char32_t c) { return c == '\t' || c == '\n' || c == '\r' || u_isUWhiteSpace(UChar32(c)); }

bool is_punctuation(char32_t c) {
  if ((c >= 33 && c <= 47) || (c >= 58 && c <= 64) || (c >= 91 && c <= 96) || (c >= 123 && c <= 126)) return true;
  return (U_GET_GC_MASK(UChar32(c)) & U_GC_P_MASK) != 0;
}

// The CJK Unified Ideographs blocks BERT treats as words of their own (not Hangul or kana).
bool is_cjk(char32_t c) {
  return (c >= 0x4E00 && c <= 0x9FFF) || (c >= 0x3400 && c <= 0x4DBF) || (c >= 0x20000 && c <= 0x2A6DF) ||
         (c >= 0x2A700 && c <= 0x2B73F) || (c >= 0x2B740 && c <= 0x2B81F) || (c >= 0x2B820 && c <= 0x2CEAF) ||
         (c >= 0xF900 && c <= 0xFAFF) || (c >= 0x2F800 && c <= 0x2FA1F);
}

std::u32string nfd(const std::u32string& s) {
  UErrorCode err = U_ZERO_ERROR;
  const icu::Normalizer2* n = icu::Normalizer2::getNFDInstance(err);
  if (U_FAILURE(err)) throw Error(std::string("ICU NFD normalizer unavailable: ") + u_errorName(err));
  const auto in = icu::UnicodeString::fromUTF32(reinterpret_cast<const UChar32*>(s.data()), int32_t(s.size()));
  const icu::UnicodeString out = n->normalize(in, err);
  if (U_FAILURE(err)) throw Error(std::string("ICU NFD normalization failed: ") + u_errorName(err));
  std::u32string r(size_t(out.countChar32()), U'\0');
  out.toUTF32(reinterpret_cast<UChar32*>(r.data()), int32_t(r.size()), err);
  return r;
}

// Steps 1-5 on code points.
std::vector<std::u32string> words_of(std::string_view utf8) {
  std::u32string a;
  for (char32_t c : utf8_to_u32(utf8)) {
    if (c == 0 || c == 0xFFFD || is_control(c)) continue;
    if (is_whitespace(c)) {
      a += U' ';
    } else if (is_cjk(c)) {
      a += U' ', a += c, a += U' ';
    } else {
      a += c;
    }
  }
  std::u32string b;
  for (char32_t c : nfd(a))
    if (u_charType(UChar32(c)) != U_NON_SPACING_MARK) b += char32_t(u_tolower(UChar32(c)));
  std::vector<std::u32string> words;
  std::u32string cur;
  auto flush = [&] {
    if (!cur.empty()) words.push_back(std::move(cur)), cur.clear();
  };
  for (char32_t c : b) {
    if (is_whitespace(c)) {
      flush();
    } else if (is_punctuation(c)) {
      flush();
      words.emplace_back(1, c);
    } else {
      cur += c;
    }
  }
  flush();
  return words;
}

}  // namespace

WordPieceTokenizer WordPieceTokenizer::load(const std::filesystem::path& vocab_txt) {
  const std::string text = read_input(vocab_txt, InputKind::text_encoder);
  std::vector<std::string> pieces;
  size_t at = 0;
  while (at < text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(at, end - at);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    pieces.push_back(std::move(line));
    at = end + 1;
  }
  return WordPieceTokenizer(std::move(pieces), "vocabulary " + vocab_txt.string());
}

WordPieceTokenizer::WordPieceTokenizer(std::vector<std::string> pieces, const std::string& where)
    : pieces_(std::move(pieces)) {
  for (size_t i = 0; i < pieces_.size(); ++i) ids_[pieces_[i]] = int32_t(i);  // a repeated piece: the last id
  unk_ = id_of("[UNK]"), cls_ = id_of("[CLS]"), sep_ = id_of("[SEP]");
  for (const char* p : {"[UNK]", "[CLS]", "[SEP]"})
    if (id_of(p) < 0)
      throw Error(where + ": no " + p + " among its " + std::to_string(pieces_.size()) +
                  " lines (not a BERT vocab.txt?)");
}

int32_t WordPieceTokenizer::id_of(const std::string& piece) const {
  const auto it = ids_.find(piece);
  return it == ids_.end() ? -1 : it->second;
}

std::vector<std::string> WordPieceTokenizer::basic_tokens(std::string_view utf8) {
  std::vector<std::string> out;
  for (const auto& w : words_of(utf8)) out.push_back(u32_to_utf8(w));
  return out;
}

void WordPieceTokenizer::word_pieces(const std::u32string& word, std::vector<int32_t>* out) const {
  if (word.size() > size_t(kMaxWordChars)) {
    out->push_back(unk_);
    return;
  }
  std::vector<int32_t> ids;
  for (size_t start = 0; start < word.size();) {
    int32_t found = -1;
    size_t end = word.size();
    for (; end > start; --end) {
      const std::string sub = (start > 0 ? "##" : "") + u32_to_utf8(word.substr(start, end - start));
      if ((found = id_of(sub)) >= 0) break;
    }
    if (found < 0) {
      out->push_back(unk_);
      return;
    }
    ids.push_back(found);
    start = end;
  }
  out->insert(out->end(), ids.begin(), ids.end());
}

std::vector<int32_t> WordPieceTokenizer::encode(std::string_view utf8, int64_t max_len) const {
  if (max_len < 2)
    throw Error("a BERT tokenizer needs room for [CLS] and [SEP] (max length " + std::to_string(max_len) + ")");
  std::vector<int32_t> ids{cls_};
  for (const auto& w : words_of(utf8)) word_pieces(w, &ids);
  if (int64_t(ids.size()) > max_len - 1) ids.resize(size_t(max_len - 1));
  ids.push_back(sep_);
  return ids;
}

}  // namespace teach::text
