#include "teach/text/mirror_text.h"

#include <cstddef>
#include <string_view>

namespace teach::text {

namespace {

bool is_letter(unsigned char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c >= 0x80; }
bool is_upper(unsigned char c) { return c >= 'A' && c <= 'Z'; }
char to_lower(unsigned char c) { return is_upper(c) ? char(c - 'A' + 'a') : char(c); }
char to_upper(unsigned char c) { return (c >= 'a' && c <= 'z') ? char(c - 'a' + 'A') : char(c); }

bool equals_ignoring_case(std::string_view word, std::string_view lower) {
  if (word.size() != lower.size()) return false;
  for (size_t i = 0; i < word.size(); ++i)
    if (to_lower(static_cast<unsigned char>(word[i])) != lower[i]) return false;
  return true;
}

// The partner of a side word written in the word's case, or empty when it is no side word.
std::string swapped(std::string_view word) {
  std::string_view partner;
  if (equals_ignoring_case(word, "left"))
    partner = "right";
  else if (equals_ignoring_case(word, "right"))
    partner = "left";
  else
    return {};
  bool all_upper = true;
  for (char c : word) all_upper = all_upper && is_upper(static_cast<unsigned char>(c));
  std::string out(partner);
  if (all_upper)
    for (char& c : out) c = to_upper(static_cast<unsigned char>(c));
  else if (is_upper(static_cast<unsigned char>(word[0])))
    out[0] = to_upper(static_cast<unsigned char>(out[0]));
  return out;
}

// Calls f(begin, end) for every word of the text.
template <class F>
void for_each_word(const std::string& text, F&& f) {
  size_t i = 0;
  while (i < text.size()) {
    if (!is_letter(static_cast<unsigned char>(text[i]))) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < text.size() && is_letter(static_cast<unsigned char>(text[j]))) ++j;
    f(i, j);
    i = j;
  }
}

}  // namespace

bool has_side_words(const std::string& text) {
  bool found = false;
  for_each_word(
      text, [&](size_t b, size_t e) { found = found || !swapped(std::string_view(text).substr(b, e - b)).empty(); });
  return found;
}

std::string mirror_text(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 8);
  size_t copied = 0;
  for_each_word(text, [&](size_t b, size_t e) {
    const std::string partner = swapped(std::string_view(text).substr(b, e - b));
    if (partner.empty()) return;
    out.append(text, copied, b - copied);
    out += partner;
    copied = e;
  });
  out.append(text, copied, std::string::npos);
  return out;
}

}  // namespace teach::text
