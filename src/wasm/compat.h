// Forced into every source of the WebAssembly build (-include): what emscripten 3.1.6's libc++ 14
// lacks, the floating-point overloads of <charconv> (it has only the integer ones):
// - std::from_chars for float and double, with the standard's rules on top of strtod: no
//   leading whitespace or '+', no hexadecimal (chars_format::hex is never asked for here);
// - std::to_chars for double: fixed with a precision (snprintf "%.*f"), and for float and double
//   the shortest form that reads back exactly (teach_to_chars_shortest).
#pragma once

#ifdef __EMSCRIPTEN__
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace std {

template <class T>
inline from_chars_result teach_from_chars_float(const char* first, const char* last, T& value) {
  const char* p = first;
  if (p != last && *p == '-') ++p;
  if (p == last || !((*p >= '0' && *p <= '9') || *p == '.' || *p == 'i' || *p == 'I' || *p == 'n' || *p == 'N') ||
      (p + 1 < last && p[0] == '0' && (p[1] == 'x' || p[1] == 'X')))
    return {first, errc::invalid_argument};
  const std::string s(first, last);  // strtod needs a terminated string
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str()) return {first, errc::invalid_argument};
  const char* stop = first + (end - s.c_str());
  if (errno == ERANGE) return {stop, errc::result_out_of_range};
  value = static_cast<T>(v);
  return {stop, errc()};
}

inline from_chars_result from_chars(const char* first, const char* last, double& value,
                                    chars_format = chars_format::general) {
  return teach_from_chars_float(first, last, value);
}
inline from_chars_result from_chars(const char* first, const char* last, float& value,
                                    chars_format = chars_format::general) {
  return teach_from_chars_float(first, last, value);
}

inline to_chars_result to_chars(char* first, char* last, double v, chars_format fmt, int precision) {
  if (fmt != chars_format::fixed) return {last, errc::value_too_large};  // only fixed is used
  const int n = std::snprintf(first, size_t(last - first), "%.*f", precision, v);
  if (n < 0 || n >= last - first) return {last, errc::value_too_large};
  return {first + n, errc()};
}
// The shortest form: the fewest significant digits that read back exactly, written as %f or %e
// would, whichever is shorter (fixed on a tie), as the standard's format-less to_chars does.
template <class T>
inline to_chars_result teach_to_chars_shortest(char* first, char* last, T v, int max_digits) {
  char sci[48], fix[400];
  int digits = max_digits;
  for (int p = 1; p <= max_digits; ++p) {
    std::snprintf(sci, sizeof sci, "%.*e", p - 1, double(v));
    if (T(std::strtod(sci, nullptr)) == v) {
      digits = p;
      break;
    }
  }
  int n = std::snprintf(sci, sizeof sci, "%.*e", digits - 1, double(v));
  const char* e = std::strchr(sci, 'e');
  const int exp10 = e ? std::atoi(e + 1) : 0;
  const char* out = sci;
  if (std::isfinite(double(v))) {
    const int decimals = digits - 1 - exp10 > 0 ? digits - 1 - exp10 : 0;
    const int m = std::snprintf(fix, sizeof fix, "%.*f", decimals, double(v));
    if (m > 0 && m <= n) out = fix, n = m;
  }
  if (n < 0 || n > last - first) return {last, errc::value_too_large};
  std::memcpy(first, out, size_t(n));
  return {first + n, errc()};
}
inline to_chars_result to_chars(char* first, char* last, double v) {
  return teach_to_chars_shortest(first, last, v, 17);
}
inline to_chars_result to_chars(char* first, char* last, float v) { return teach_to_chars_shortest(first, last, v, 9); }

}  // namespace std
#endif
