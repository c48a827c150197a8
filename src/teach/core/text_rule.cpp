#include "teach/core/text_rule.h"

#include <cstdint>
#include <cstdio>

#include "teach/core/error.h"

namespace teach {
namespace {

std::string code_point(uint32_t c) {
  char s[16];
  std::snprintf(s, sizeof s, "U+%04X", unsigned(c));
  return s;
}

}  // namespace

std::string checked_text(std::string_view text, const std::string& what) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    // The length of the sequence from its first byte, and the smallest code point it may hold
    // (shorter forms are overlong encodings, refused).
    const int n = b < 0x80 ? 1 : (b >> 5) == 0x6 ? 2 : (b >> 4) == 0xE ? 3 : (b >> 3) == 0x1E ? 4 : 0;
    uint32_t c = n == 1 ? b : n == 2 ? b & 0x1F : n == 3 ? b & 0x0F : b & 0x07;
    bool ok = n > 0 && i + size_t(n) <= text.size();
    for (int k = 1; ok && k < n; ++k) {
      const auto x = static_cast<unsigned char>(text[i + size_t(k)]);
      ok = (x >> 6) == 0x2;
      c = (c << 6) | (x & 0x3F);
    }
    static constexpr uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (!ok || c < kMin[n] || c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF))
      throw Error(what + " is not valid UTF-8 (at byte " + std::to_string(i + 1) + ")");
    if (c == '\t') {
      out += ' ';
    } else if (c < 0x20 || (c >= 0x7F && c <= 0x9F) || (c >= 0x202A && c <= 0x202E) || (c >= 0x2066 && c <= 0x2069)) {
      throw Error(what + " has the control character " + code_point(c) +
                  "; texts may not hold control characters (a tab becomes a space)");
    } else {
      out.append(text.substr(i, size_t(n)));
    }
    i += size_t(n);
  }
  return out;
}

}  // namespace teach
