#include "teach/text/tokenizer.h"

#if !TEACH_TEXT_NO_ICU
#include <unicode/normalizer2.h>
#include <unicode/unistr.h>
#endif

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>

#include "teach/core/error.h"
#include "teach/core/input_file.h"

namespace teach::text {

std::u32string utf8_to_u32(std::string_view s) {
  std::u32string out;
  out.reserve(s.size());
  size_t i = 0;
  auto bad = [&](size_t at) { return Error("invalid UTF-8 at byte " + std::to_string(at) + " of the text"); };
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      out.push_back(c);
      ++i;
      continue;
    }
    int n;
    char32_t cp, min;
    if ((c & 0xE0) == 0xC0)
      n = 1, cp = c & 0x1F, min = 0x80;
    else if ((c & 0xF0) == 0xE0)
      n = 2, cp = c & 0x0F, min = 0x800;
    else if ((c & 0xF8) == 0xF0)
      n = 3, cp = c & 0x07, min = 0x10000;
    else
      throw bad(i);
    for (int k = 1; k <= n; ++k) {
      if (i + k >= s.size()) throw bad(i);
      const unsigned char cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0) != 0x80) throw bad(i);
      cp = (cp << 6) | (cc & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) throw bad(i);
    out.push_back(cp);
    i += n + 1;
  }
  return out;
}

std::string u32_to_utf8(std::u32string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char32_t c : s) {
    if (c < 0x80) {
      out.push_back(static_cast<char>(c));
    } else if (c < 0x800) {
      out.push_back(static_cast<char>(0xC0 | (c >> 6)));
      out.push_back(static_cast<char>(0x80 | (c & 0x3F)));
    } else if (c < 0x10000) {
      out.push_back(static_cast<char>(0xE0 | (c >> 12)));
      out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (c & 0x3F)));
    } else {
      out.push_back(static_cast<char>(0xF0 | (c >> 18)));
      out.push_back(static_cast<char>(0x80 | ((c >> 12) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (c & 0x3F)));
    }
  }
  return out;
}

std::u16string utf8_to_u16(std::string_view s) {
  const std::u32string cps = utf8_to_u32(s);
  std::u16string out;
  out.reserve(cps.size());
  for (char32_t c : cps) {
    if (c < 0x10000) {
      out.push_back(static_cast<char16_t>(c));
    } else {
      out.push_back(static_cast<char16_t>(0xD800 + ((c - 0x10000) >> 10)));
      out.push_back(static_cast<char16_t>(0xDC00 + ((c - 0x10000) & 0x3FF)));
    }
  }
  return out;
}

std::u16string UseTokenizer::preprocess(std::string_view utf8) {
  std::u16string units = utf8_to_u16(utf8);  // validates
  const bool ascii = std::all_of(units.begin(), units.end(), [](char16_t c) { return c < 0x80; });
#if TEACH_TEXT_NO_ICU
  // The WebAssembly build has no ICU: its callers normalise first (src/wasm/api.js, with
  // String.prototype.normalize("NFKC")), and the text arrives in NFKC.
  (void)ascii;
#else
  if (!ascii) {  // ASCII text is already in NFKC
    UErrorCode err = U_ZERO_ERROR;
    const icu::Normalizer2* nfkc = icu::Normalizer2::getNFKCInstance(err);
    if (U_FAILURE(err)) throw Error(std::string("ICU NFKC normalizer unavailable: ") + u_errorName(err));
    icu::UnicodeString in(units.data(), static_cast<int32_t>(units.size()));
    icu::UnicodeString norm = nfkc->normalize(in, err);
    if (U_FAILURE(err)) throw Error(std::string("NFKC normalization failed: ") + u_errorName(err));
    units.assign(norm.getBuffer(), static_cast<size_t>(norm.length()));
  }
#endif
  if (units.empty()) return units;
  std::u16string out;
  out.reserve(units.size() + 1);
  out.push_back(u'\u2581');
  for (char16_t c : units) out.push_back(c == u' ' ? u'\u2581' : c);
  return out;
}

int32_t UseTokenizer::child(int32_t node, char16_t c) const {
  const auto& ch = trie_[node].children;
  auto it = std::lower_bound(ch.begin(), ch.end(), c, [](const auto& p, char16_t v) { return p.first < v; });
  return (it != ch.end() && it->first == c) ? it->second : -1;
}

int32_t UseTokenizer::add_child(int32_t node, char16_t c) {
  int32_t found = child(node, c);
  if (found >= 0) return found;
  const int32_t id = static_cast<int32_t>(trie_.size());
  trie_.emplace_back();
  auto& ch = trie_[node].children;
  auto it = std::lower_bound(ch.begin(), ch.end(), c, [](const auto& p, char16_t v) { return p.first < v; });
  ch.insert(it, {c, id});
  return id;
}

UseTokenizer::UseTokenizer(const std::vector<std::pair<std::string, double>>& vocab, int reserved) {
  if (reserved < 1 || vocab.size() <= static_cast<size_t>(reserved))
    throw Error("tokenizer vocabulary has " + std::to_string(vocab.size()) + " entries, needs more than " +
                std::to_string(reserved));
  trie_.emplace_back();
  pieces_.reserve(vocab.size());
  for (size_t i = 0; i < vocab.size(); ++i) {
    const auto& [piece, score] = vocab[i];
    std::u16string units;
    try {
      units = utf8_to_u16(piece);
    } catch (const Error&) {
      throw Error("tokenizer vocabulary entry " + std::to_string(i) + " is not valid UTF-8");
    }
    pieces_.push_back(piece);
    utf16_len_.push_back(static_cast<int32_t>(units.size()));
    if (static_cast<int>(i) < reserved || units.empty()) continue;
    // As the original trie: a later duplicate piece overwrites the earlier id and score.
    int32_t node = 0;
    for (char16_t c : units) node = add_child(node, c);
    trie_[node].id = static_cast<int32_t>(i);
    trie_[node].score = score;
  }
}

UseTokenizer UseTokenizer::load(const std::filesystem::path& vocab_json) {
  const std::string text = read_input(vocab_json, InputKind::text_encoder);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    throw Error(vocab_json.string() + ": invalid JSON: " + msg);
  }
  if (!j.is_array()) throw Error(vocab_json.string() + ": expected an array of [piece, score] pairs");
  std::vector<std::pair<std::string, double>> vocab;
  vocab.reserve(j.size());
  for (size_t i = 0; i < j.size(); ++i) {
    const auto& e = j[i];
    if (!e.is_array() || e.size() != 2 || !e[0].is_string() || !(e[1].is_number() || e[1].is_null()))
      throw Error(vocab_json.string() + ": entry " + std::to_string(i) + " is not a [piece, score] pair");
    // The package's vocab.json has null scores (":", "://", "▁:)", ...); the original adds them
    // as JavaScript does, where null counts as 0.
    vocab.emplace_back(e[0].get<std::string>(), e[1].is_null() ? 0.0 : e[1].get<double>());
  }
  try {
    return UseTokenizer(vocab);
  } catch (const Error& e) {
    throw Error(vocab_json.string() + ": " + e.what());
  }
}

const std::string& UseTokenizer::piece(int32_t id) const {
  if (id < 0 || static_cast<size_t>(id) >= pieces_.size())
    throw Error("token id " + std::to_string(id) + " is outside the vocabulary of " + std::to_string(pieces_.size()));
  return pieces_[id];
}

std::vector<int32_t> UseTokenizer::encode(std::string_view utf8) const {
  const std::u16string sym = preprocess(utf8);
  const size_t n = sym.size();
  struct Cand {
    int32_t len;
    int32_t id;
    double score;
  };
  // ends[e]: the candidates ending at e, in increasing start order (the order the original's
  // lattice visits them: its per-end object is keyed by start position).
  std::vector<std::vector<Cand>> ends(n + 1);
  for (size_t i = 0; i < n; ++i) {
    bool any = false;
    int32_t node = child(0, sym[i]);
    for (size_t k = 0; i + k < n && node >= 0; ++k) {
      if (trie_[node].id >= 0) {
        ends[i + k + 1].push_back({static_cast<int32_t>(k + 1), trie_[node].id, trie_[node].score});
        any = true;
      }
      node = (i + k + 1 < n) ? child(node, sym[i + k + 1]) : -1;
    }
    if (!any) ends[i + 1].push_back({1, kUnknownId, 0.0});
  }
  // Starts are pushed in increasing i, so each ends[e] is already in increasing start order.
  std::vector<double> best(n + 1, 0.0);
  std::vector<int32_t> words(n + 1, 0);
  for (size_t e = 0; e <= n; ++e) {
    for (const Cand& c : ends[e]) {
      const double score = c.score + best[e - c.len];
      if (best[e] == 0 || score >= best[e]) {
        best[e] = score;
        words[e] = c.id;
      }
    }
  }
  std::vector<int32_t> backward;
  for (int64_t it = static_cast<int64_t>(n); it > 0;) {
    const int32_t id = words[it];
    backward.push_back(id);
    it -= std::max(utf16_len_[id], 1);  // (an empty piece 0 would hang the original)
  }
  std::vector<int32_t> merged;
  merged.reserve(backward.size());
  bool prev_unknown = false;
  for (int32_t id : backward) {
    if (!(prev_unknown && id == kUnknownId)) merged.push_back(id);
    prev_unknown = id == kUnknownId;
  }
  std::reverse(merged.begin(), merged.end());
  return merged;
}

}  // namespace teach::text
