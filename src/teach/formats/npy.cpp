#include "teach/formats/npy.h"
#include "teach/formats/zip_archive.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <string_view>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"

namespace teach::formats {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kMagic = "\x93NUMPY";
constexpr std::size_t kMaxHeaderBytes = 1 << 20;  // numpy itself caps headers far lower
constexpr std::size_t kMaxDims = 64;
constexpr std::size_t kMaxStringWidth = 1 << 20;

std::string shape_str(const std::vector<int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

// Element count of `shape`, or -1 when it overflows int64.
int64_t checked_count(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t d : shape)
    if (d < 0 || __builtin_mul_overflow(n, d, &n)) return -1;
  return n;
}

// ---- UTF-8 <-> UTF-32 for numpy's unicode arrays ----

void append_utf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out += char(cp);
  } else if (cp < 0x800) {
    out += char(0xC0 | (cp >> 6));
    out += char(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += char(0xE0 | (cp >> 12));
    out += char(0x80 | ((cp >> 6) & 0x3F));
    out += char(0x80 | (cp & 0x3F));
  } else {
    out += char(0xF0 | (cp >> 18));
    out += char(0x80 | ((cp >> 12) & 0x3F));
    out += char(0x80 | ((cp >> 6) & 0x3F));
    out += char(0x80 | (cp & 0x3F));
  }
}

bool valid_code_point(uint32_t cp) { return cp <= 0x10FFFF && (cp < 0xD800 || cp > 0xDFFF); }

std::vector<uint32_t> decode_utf8(const std::string& s, const std::string& name) {
  std::vector<uint32_t> cps;
  for (std::size_t i = 0; i < s.size();) {
    const auto b = static_cast<unsigned char>(s[i]);
    int extra = b < 0x80 ? 0 : (b >> 5) == 0x6 ? 1 : (b >> 4) == 0xE ? 2 : (b >> 3) == 0x1E ? 3 : -1;
    if (extra < 0 || i + extra >= s.size()) throw Error(name + ": string is not valid UTF-8");
    uint32_t cp = extra == 0 ? b : (b & (0x3F >> extra));
    for (int k = 1; k <= extra; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      if ((c >> 6) != 0x2) throw Error(name + ": string is not valid UTF-8");
      cp = (cp << 6) | (c & 0x3F);
    }
    const uint32_t min_cp[] = {0, 0x80, 0x800, 0x10000};
    if (cp < min_cp[extra] || !valid_code_point(cp)) throw Error(name + ": string is not valid UTF-8");
    cps.push_back(cp);
    i += extra + 1;
  }
  return cps;
}

// ---- the header: a Python dict literal such as
//      {'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), } ----

struct Header {
  std::string descr;
  bool fortran_order = false;
  std::vector<int64_t> shape;
};

class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& name) : s_(text), name_(name) {}

  Header parse() {
    Header h;
    bool seen_descr = false, seen_order = false, seen_shape = false;
    expect('{');
    while (true) {
      skip_ws();
      if (peek() == '}') break;
      const std::string key = string_literal();
      expect(':');
      skip_ws();
      if (key == "descr") {
        if (peek() == '[') fail("structured (record) dtypes are not supported");
        h.descr = string_literal();
        seen_descr = true;
      } else if (key == "fortran_order") {
        h.fortran_order = boolean();
        seen_order = true;
      } else if (key == "shape") {
        h.shape = tuple();
        seen_shape = true;
      } else {
        fail("unexpected header key '" + printable(key) + "'");
      }
      skip_ws();
      if (peek() == ',') ++pos_;
    }
    ++pos_;
    skip_ws();
    if (pos_ != s_.size()) fail("junk after the header dict");
    if (!seen_descr || !seen_order || !seen_shape) fail("header lacks one of 'descr', 'fortran_order', 'shape'");
    return h;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw Error(name_ + ": bad .npy header: " + what); }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skip_ws() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\t' || s_[pos_] == '\r')) ++pos_;
  }
  void expect(char c) {
    skip_ws();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string string_literal() {
    skip_ws();
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted string");
    const std::size_t end = s_.find(q, pos_ + 1);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string out(s_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return out;
  }
  bool boolean() {
    if (s_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (s_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    fail("expected True or False");
  }
  std::vector<int64_t> tuple() {
    expect('(');
    std::vector<int64_t> dims;
    while (true) {
      skip_ws();
      if (peek() == ')') break;
      if (peek() < '0' || peek() > '9') fail("shape must hold non-negative integers");
      int64_t v = 0;
      while (peek() >= '0' && peek() <= '9') {
        if (__builtin_mul_overflow(v, 10, &v) || __builtin_add_overflow(v, peek() - '0', &v))
          fail("shape dimension overflows");
        ++pos_;
      }
      if (peek() == 'L') ++pos_;  // Python 2 long literal, e.g. (3L,)
      dims.push_back(v);
      if (dims.size() > kMaxDims) fail("too many dimensions");
      skip_ws();
      if (peek() == ',') {
        ++pos_;
      } else if (peek() != ')') {
        fail("malformed shape tuple");
      }
    }
    ++pos_;
    return dims;
  }

  std::string_view s_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

// Sets dtype and item_size from a descr string such as "<f8".
void apply_descr(NpyArray& a, const std::string& descr) {
  auto unsupported = [&](const std::string& why) {
    throw Error(a.name + ": " + why + " (dtype '" + printable(descr) + "')");
  };
  if (descr.size() < 2) unsupported("unsupported dtype");
  const char order = descr[0], kind = descr[1];
  const std::string rest = descr.substr(2);
  if (kind == 'O') unsupported("object arrays (pickled Python objects) are not supported");
  if (kind == 'V') unsupported("structured / void dtypes are not supported");
  if (order == '>' && kind != 'S' && rest != "1") unsupported("big-endian data is not supported");
  if (order != '<' && order != '|' && order != '>') unsupported("unsupported byte order");
  if (kind == 'U' || kind == 'S') {
    const auto digit = [](char c) { return c >= '0' && c <= '9'; };
    if (rest.empty() || rest.size() > 8 || !std::all_of(rest.begin(), rest.end(), digit))
      unsupported("bad string width");
    const std::size_t width = std::stoul(rest);
    // numpy never writes width 0 (it stores S0/U0 arrays as width 1); with zero-byte items
    // the size check against the file would let any element count through.
    if (width == 0) unsupported("zero-width strings are not supported");
    if (width > kMaxStringWidth) unsupported("absurd string width");
    if (kind == 'U' && order == '|') unsupported("unicode data needs a byte order");
    a.dtype = kind == 'U' ? NpyType::unicode : NpyType::bytes;
    a.item_size = kind == 'U' ? 4 * width : width;
    return;
  }
  static const struct {
    char kind;
    const char* size;
    NpyType t;
    std::size_t bytes;
  } kTypes[] = {{'f', "4", NpyType::f4, 4}, {'f', "8", NpyType::f8, 8}, {'i', "4", NpyType::i4, 4},
                {'i', "8", NpyType::i8, 8}, {'u', "1", NpyType::u1, 1}, {'b', "1", NpyType::b1, 1}};
  for (const auto& t : kTypes) {
    if (t.kind == kind && rest == t.size) {
      a.dtype = t.t;
      a.item_size = t.bytes;
      return;
    }
  }
  unsupported("unsupported dtype");
}

template <typename T>
T load_le(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // the host is little-endian, like the data
  return v;
}

std::size_t numeric_item_size(NpyType t) {
  switch (t) {
    case NpyType::f4:
    case NpyType::i4:
      return 4;
    case NpyType::f8:
    case NpyType::i8:
      return 8;
    case NpyType::u1:
    case NpyType::b1:
      return 1;
    default:
      return 0;
  }
}

// Guards hand-built arrays: item size fits the dtype and the bytes fill the shape exactly.
void check_layout(const NpyArray& a, const std::string& label) {
  const bool ok_item = a.dtype == NpyType::unicode ? a.item_size % 4 == 0
                       : a.dtype == NpyType::bytes ? true
                                                   : a.item_size == numeric_item_size(a.dtype);
  if (!ok_item) throw Error(label + ": item size " + std::to_string(a.item_size) + " does not fit its dtype");
  if (a.shape.size() > kMaxDims) throw Error(label + ": too many dimensions");
  const int64_t count = a.size();
  if (count < 0 || a.data.size() != uint64_t(count) * a.item_size)
    throw Error(label + ": data size " + std::to_string(a.data.size()) + " does not match shape " + shape_str(a.shape) +
                " of '" + a.descr() + "'");
}

template <typename Out>
std::vector<Out> convert(const NpyArray& a, bool allow_float, const char* wanted) {
  if (a.is_string() || (!allow_float && (a.dtype == NpyType::f4 || a.dtype == NpyType::f8)))
    throw Error(a.name + ": expected " + wanted + ", got dtype '" + a.descr() + "'");
  check_layout(a, a.name);
  const int64_t n = a.size();
  std::vector<Out> out(n);
  const uint8_t* p = a.data.data();
  for (int64_t i = 0; i < n; ++i, p += a.item_size) {
    switch (a.dtype) {
      case NpyType::f4:
        out[i] = static_cast<Out>(load_le<float>(p));
        break;
      case NpyType::f8:
        out[i] = static_cast<Out>(load_le<double>(p));
        break;
      case NpyType::i4:
        out[i] = static_cast<Out>(load_le<int32_t>(p));
        break;
      case NpyType::i8:
        out[i] = static_cast<Out>(load_le<int64_t>(p));
        break;
      case NpyType::u1:
        out[i] = static_cast<Out>(*p);
        break;
      case NpyType::b1:
        out[i] = static_cast<Out>(*p != 0);
        break;
      default:
        break;  // strings were refused above
    }
  }
  return out;
}

template <typename T>
NpyArray from_pod(NpyType dtype, std::vector<int64_t> shape, std::span<const T> values) {
  const int64_t n = checked_count(shape);
  if (n < 0 || uint64_t(n) != values.size())
    throw Error("NpyArray: " + std::to_string(values.size()) + " values do not fill shape " + shape_str(shape));
  NpyArray a;
  a.dtype = dtype;
  a.item_size = sizeof(T);
  a.shape = std::move(shape);
  a.data.resize(values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(a.data.data(), values.data(), a.data.size());
  return a;
}

NpyArray from_strings(NpyType dtype, std::vector<int64_t> shape, std::span<const std::string> values,
                      std::size_t width) {
  const int64_t n = checked_count(shape);
  if (n < 0 || uint64_t(n) != values.size())
    throw Error("NpyArray: " + std::to_string(values.size()) + " strings do not fill shape " + shape_str(shape));
  const bool uni = dtype == NpyType::unicode;
  std::vector<std::vector<uint32_t>> cps;
  std::size_t longest = 1;  // numpy never makes zero-width string arrays from data
  for (const auto& v : values) {
    if (uni) cps.push_back(decode_utf8(v, "NpyArray"));
    longest = std::max(longest, uni ? cps.back().size() : v.size());
  }
  if (width == 0) width = longest;
  if (longest > width && !values.empty())
    throw Error("NpyArray: a string is longer than the width " + std::to_string(width));
  NpyArray a;
  a.dtype = dtype;
  a.item_size = uni ? 4 * width : width;
  a.shape = std::move(shape);
  a.data.assign(values.size() * a.item_size, 0);
  for (std::size_t i = 0; i < values.size(); ++i) {
    uint8_t* dst = a.data.data() + i * a.item_size;
    if (uni) {
      for (std::size_t k = 0; k < cps[i].size(); ++k) std::memcpy(dst + 4 * k, &cps[i][k], 4);
    } else {
      std::memcpy(dst, values[i].data(), values[i].size());
    }
  }
  return a;
}

// The .npy header for `a`'s dtype and shape.
std::vector<uint8_t> npy_header(const NpyArray& a) {
  std::string header = "{'descr': '" + a.descr() + "', 'fortran_order': False, 'shape': " + shape_str(a.shape) + ", }";
  // numpy pads with spaces and a final newline so the data starts on a 64-byte boundary. Our
  // headers (at most 64 dimensions) always fit version 1.0's 16-bit length.
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::vector<uint8_t> out(kMagic.begin(), kMagic.end());
  out.push_back(1);
  out.push_back(0);
  out.push_back(uint8_t(header.size()));
  out.push_back(uint8_t(header.size() >> 8));
  out.insert(out.end(), header.begin(), header.end());
  return out;
}

// The .npy image of `a`; `label` names it in errors.
std::vector<uint8_t> npy_image(const NpyArray& a, const std::string& label) {
  check_layout(a, label);
  auto out = npy_header(a);
  out.insert(out.end(), a.data.begin(), a.data.end());
  return out;
}

}  // namespace

// ---- NpyArray ----

int64_t NpyArray::size() const { return checked_count(shape); }

std::string NpyArray::descr() const {
  switch (dtype) {
    case NpyType::f4:
      return "<f4";
    case NpyType::f8:
      return "<f8";
    case NpyType::i4:
      return "<i4";
    case NpyType::i8:
      return "<i8";
    case NpyType::u1:
      return "|u1";
    case NpyType::b1:
      return "|b1";
    case NpyType::unicode:
      return "<U" + std::to_string(item_size / 4);
    case NpyType::bytes:
      return "|S" + std::to_string(item_size);
  }
  return "?";
}

std::vector<double> NpyArray::to_doubles() const { return convert<double>(*this, true, "numbers"); }
std::vector<float> NpyArray::to_floats() const { return convert<float>(*this, true, "numbers"); }
std::vector<int64_t> NpyArray::to_int64s() const { return convert<int64_t>(*this, false, "integers"); }

std::vector<std::string> NpyArray::to_strings() const {
  if (!is_string()) throw Error(name + ": expected strings, got dtype '" + descr() + "'");
  check_layout(*this, name);
  const int64_t n = size();
  std::vector<std::string> out(n);
  for (int64_t i = 0; i < n; ++i) {
    const uint8_t* p = data.data() + i * item_size;
    if (dtype == NpyType::bytes) {
      std::size_t len = item_size;
      while (len > 0 && p[len - 1] == 0) --len;
      out[i].assign(reinterpret_cast<const char*>(p), len);
      continue;
    }
    std::size_t len = item_size / 4;
    while (len > 0 && load_le<uint32_t>(p + 4 * (len - 1)) == 0) --len;
    for (std::size_t k = 0; k < len; ++k) {
      const uint32_t cp = load_le<uint32_t>(p + 4 * k);
      if (!valid_code_point(cp)) throw Error(name + ": invalid unicode code point " + std::to_string(cp));
      append_utf8(out[i], cp);
    }
  }
  return out;
}

double NpyArray::scalar_double() const {
  if (size() != 1) throw Error(name + ": expected a single number, got shape " + shape_str(shape));
  return to_doubles()[0];
}

std::string NpyArray::scalar_string() const {
  if (size() != 1) throw Error(name + ": expected a single string, got shape " + shape_str(shape));
  return to_strings()[0];
}

NpyArray NpyArray::from_f8(std::vector<int64_t> shape, std::span<const double> v) {
  return from_pod(NpyType::f8, std::move(shape), v);
}
NpyArray NpyArray::from_f4(std::vector<int64_t> shape, std::span<const float> v) {
  return from_pod(NpyType::f4, std::move(shape), v);
}
NpyArray NpyArray::from_i4(std::vector<int64_t> shape, std::span<const int32_t> v) {
  return from_pod(NpyType::i4, std::move(shape), v);
}
NpyArray NpyArray::from_i8(std::vector<int64_t> shape, std::span<const int64_t> v) {
  return from_pod(NpyType::i8, std::move(shape), v);
}
NpyArray NpyArray::from_u1(std::vector<int64_t> shape, std::span<const uint8_t> v) {
  return from_pod(NpyType::u1, std::move(shape), v);
}
NpyArray NpyArray::from_b1(std::vector<int64_t> shape, const std::vector<bool>& v) {
  const std::vector<uint8_t> bytes(v.begin(), v.end());
  return from_pod(NpyType::b1, std::move(shape), std::span<const uint8_t>(bytes));
}
NpyArray NpyArray::from_unicode(std::vector<int64_t> shape, std::span<const std::string> v, std::size_t width) {
  return from_strings(NpyType::unicode, std::move(shape), v, width);
}
NpyArray NpyArray::from_bytes(std::vector<int64_t> shape, std::span<const std::string> v, std::size_t width) {
  return from_strings(NpyType::bytes, std::move(shape), v, width);
}

// ---- .npy ----

std::size_t npy_header_size(std::span<const uint8_t> bytes, const std::string& name) {
  if (bytes.size() < 10) throw Error(name + ": truncated: too short for an .npy header");
  if (std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0)
    throw Error(name + ": not an .npy file (bad magic bytes)");
  const int major = bytes[6], minor = bytes[7];
  std::size_t header_len = 0, start = 0;
  if (major == 1 && minor == 0) {
    header_len = load_le<uint16_t>(&bytes[8]);
    start = 10;
  } else if ((major == 2 || major == 3) && minor == 0) {
    if (bytes.size() < 12) throw Error(name + ": truncated: too short for an .npy header");
    header_len = load_le<uint32_t>(&bytes[8]);
    start = 12;
  } else {
    throw Error(name + ": unsupported .npy format version " + std::to_string(major) + "." + std::to_string(minor));
  }
  if (header_len > kMaxHeaderBytes) throw Error(name + ": absurd .npy header length " + std::to_string(header_len));
  return start + header_len;
}

NpyArray read_npy_header(std::span<const uint8_t> bytes, const std::string& name, std::size_t& data_offset) {
  const std::size_t end = npy_header_size(bytes, name), start = bytes[6] == 1 ? 10 : 12;
  if (end > bytes.size())
    throw Error(name + ": truncated .npy header (" + std::to_string(end - start) + " bytes declared, " +
                std::to_string(bytes.size() - start) + " present)");
  const std::string_view text(reinterpret_cast<const char*>(bytes.data() + start), end - start);
  const Header h = HeaderParser(text, name).parse();
  NpyArray a;
  a.name = name;
  apply_descr(a, h.descr);
  if (h.fortran_order) throw Error(name + ": Fortran-order arrays are not supported (C order only)");
  a.shape = h.shape;
  const int64_t count = checked_count(a.shape);
  uint64_t need = 0;
  if (count < 0 || __builtin_mul_overflow(uint64_t(count), uint64_t(a.item_size), &need))
    throw Error(name + ": absurd shape " + shape_str(a.shape) + " (size overflows)");
  data_offset = end;
  return a;
}

uint64_t NpyArray::bytes() const { return uint64_t(size()) * item_size; }

NpyArray read_npy(std::span<const uint8_t> bytes, const std::string& name) {
  std::size_t start = 0;
  NpyArray a = read_npy_header(bytes, name, start);
  const uint64_t need = a.bytes(), have = bytes.size() - start;
  if (need > have)
    throw Error(name + ": truncated data: shape " + shape_str(a.shape) + " of '" + a.descr() + "' needs " +
                std::to_string(need) + " bytes, " + std::to_string(have) + " present");
  if (need < have) throw Error(name + ": " + std::to_string(have - need) + " unexpected bytes after the array data");
  a.data.assign(bytes.begin() + std::ptrdiff_t(start), bytes.end());
  return a;
}

std::vector<uint8_t> serialize_npy(const NpyArray& a) { return npy_image(a, a.name); }
std::vector<uint8_t> serialize_npy_header(const NpyArray& a) { return npy_header(a); }

NpyArray load_npy(const fs::path& path) {
  const std::string bytes = read_input(path, InputKind::numpy);
  return read_npy(std::span(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), path.string());
}

// ---- .npz ----

NpyMap load_npz(const fs::path& path, std::span<const std::string> only) {
  const std::string file = path.string();
  constexpr std::string_view kExt = ".npy";
  auto is_npy = [&](const std::string& m) {
    return m.size() > kExt.size() && m.compare(m.size() - kExt.size(), kExt.size(), kExt) == 0;
  };
  auto key_of = [&](const std::string& m) { return is_npy(m) ? m.substr(0, m.size() - kExt.size()) : m; };
  auto wanted = [&](const std::string& m) {
    return is_npy(m) && (only.empty() || std::find(only.begin(), only.end(), key_of(m)) != only.end());
  };
  check_input_file(path, InputKind::numpy);  // libzip would wait on a FIFO
  const auto members = read_zip(path, wanted, [&](const std::string& m) { return file + ":" + printable(key_of(m)); });
  NpyMap out;
  for (const auto& z : members) {
    const std::string key = key_of(z.name);
    if (!only.empty() && std::find(only.begin(), only.end(), key) == only.end()) continue;
    if (!is_npy(z.name)) throw Error(file + ": member '" + printable(z.name) + "' is not an .npy array");
    const std::string label = file + ":" + printable(key);
    if (out.count(key)) throw Error(label + ": duplicate member");
    out.emplace(key, read_npy(z.bytes, label));
  }
  return out;
}

std::string npz_bytes(const NpyMap& arrays, const std::string& label) {
  std::vector<ZipEntry> members;
  for (const auto& [key, a] : arrays) {
    if (key.empty()) throw Error(label + ": an array needs a non-empty name");
    members.push_back({key + ".npy", npy_image(a, label + ":" + key), false});
  }
  return stored_zip_bytes(members, label);
}

void write_npz(const fs::path& path, const NpyMap& arrays, bool compress, std::span<const std::string> stored) {
  const std::string file = path.string();
  std::vector<ZipEntry> members;
  for (const auto& [key, a] : arrays) {
    if (key.empty()) throw Error(file + ": an array needs a non-empty name");
    const bool store = std::find(stored.begin(), stored.end(), key) != stored.end();
    members.push_back({key + ".npy", npy_image(a, file + ":" + key), compress && !store});
  }
  write_file_atomic_via(path, [&](const fs::path& tmp) { write_zip(tmp, members, file); });
}

}  // namespace teach::formats
