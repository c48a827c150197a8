// Forced into every source of the WebAssembly build (-include): what emscripten 3.1.6's libc++ 14
// lacks, the floating-point overloads of <charconv> (it has only the integer ones):
// - std::from_chars for float and double, with the standard's rules on top of strtod: no
//   leading whitespace or '+', no hexadecimal (chars_format::hex is never asked for here);
// - std::to_chars for double: fixed with a precision (snprintf "%.*f"), and the shortest form
//   that reads back exactly (the fewest "%.*g" digits that round-trip; the same text as
//   libc++'s shortest form for the values teach writes: frame times, fps, joint coordinates).
#pragma once

#ifdef __EMSCRIPTEN__
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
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
inline to_chars_result to_chars(char* first, char* last, double v) {
  char buf[40];
  int n = 0;
  for (int p = 1; p <= 17; ++p) {
    n = std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  if (n < 0 || n > last - first) return {last, errc::value_too_large};
  for (int i = 0; i < n; ++i) first[i] = buf[i];
  return {first + n, errc()};
}
inline to_chars_result to_chars(char* first, char* last, float v) {
  char buf[40];
  int n = 0;
  for (int p = 1; p <= 9; ++p) {
    n = std::snprintf(buf, sizeof buf, "%.*g", p, double(v));
    if (std::strtof(buf, nullptr) == v) break;
  }
  if (n < 0 || n > last - first) return {last, errc::value_too_large};
  for (int i = 0; i < n; ++i) first[i] = buf[i];
  return {first + n, errc()};
}

}  // namespace std
#endif
