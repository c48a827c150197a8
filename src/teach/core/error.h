// One exception type for every user-facing failure. Its message is a single line that names
// the problem (file, line, field, value); front ends print it and exit non-zero.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include "teach/teach.hpp"

namespace teach {

// teach::Error is the public API's (teach/teach.hpp): one type from the core to the front ends.

// Text taken from an input file, made safe to quote in an error message: control bytes
// (newlines included) become \xNN escapes, so the message stays one line, and anything past
// `max` bytes becomes "...".
inline std::string printable(std::string_view s, std::size_t max = 80) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < max; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += char(c);
    }
  }
  if (s.size() > max) out += "...";
  return out;
}

}  // namespace teach
