// NumPy .npy / .npz reading and writing without Python or torch.
//
// Supported: format versions 1.0, 2.0 and 3.0; C order; little-endian float32/float64/int32/
// int64, uint8, bool, fixed-width unicode (<U{n}) and bytes (|S{n}) strings. Everything else
// (Fortran order, big-endian data, object arrays/pickles, structured dtypes) is rejected with a
// one-line teach::Error naming the file and the problem. Sizes read from a file are checked
// against the bytes that are really there before anything is allocated.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace teach::formats {

enum class NpyType { f4, f8, i4, i8, u1, b1, unicode, bytes };

// One array: C-order elements as raw little-endian bytes.
struct NpyArray {
  std::string name;  // used in error messages, e.g. "clip.npz:poses"
  NpyType dtype = NpyType::f8;
  std::size_t item_size = 8;   // bytes per element: 4 * width for unicode, width for bytes
  std::vector<int64_t> shape;  // empty: a 0-d scalar
  std::vector<uint8_t> data;

  int64_t size() const;       // number of elements (1 for a 0-d array)
  uint64_t bytes() const;     // of the data: size() * item_size
  std::string descr() const;  // numpy's dtype string, e.g. "<f8", "<U7", "|S6"
  bool is_string() const { return dtype == NpyType::unicode || dtype == NpyType::bytes; }

  // Typed copies of all elements. Numbers convert between numeric types (bool counts as
  // 0/1); integers refuse floats, numbers refuse strings and the reverse.
  std::vector<double> to_doubles() const;
  std::vector<float> to_floats() const;
  std::vector<int64_t> to_int64s() const;
  std::vector<std::string> to_strings() const;  // UTF-8, trailing NULs removed
  // The single element of a 0-d or one-element array.
  double scalar_double() const;
  std::string scalar_string() const;

  static NpyArray from_f8(std::vector<int64_t> shape, std::span<const double> values);
  static NpyArray from_f4(std::vector<int64_t> shape, std::span<const float> values);
  static NpyArray from_i4(std::vector<int64_t> shape, std::span<const int32_t> values);
  static NpyArray from_i8(std::vector<int64_t> shape, std::span<const int64_t> values);
  static NpyArray from_u1(std::vector<int64_t> shape, std::span<const uint8_t> values);
  static NpyArray from_b1(std::vector<int64_t> shape, const std::vector<bool>& values);
  // width 0: the longest value (in code points for unicode, bytes for bytes; at least 1).
  static NpyArray from_unicode(std::vector<int64_t> shape, std::span<const std::string> values, std::size_t width = 0);
  static NpyArray from_bytes(std::vector<int64_t> shape, std::span<const std::string> values, std::size_t width = 0);
};

using NpyMap = std::map<std::string, NpyArray>;

// Parses one .npy image; `name` labels error messages.
NpyArray read_npy(std::span<const uint8_t> bytes, const std::string& name);
// For reading an image in place: the length of its header (magic to padding) from its first
// 12 bytes (or all of it when shorter), then the header itself from bytes holding at least
// that much: an array with its dtype and shape and no data, the data starting at `data_offset`.
std::size_t npy_header_size(std::span<const uint8_t> bytes, const std::string& name);
NpyArray read_npy_header(std::span<const uint8_t> bytes, const std::string& name, std::size_t& data_offset);
// The .npy image of `a`, laid out as numpy writes it (format version 1.0), and its header
// alone (the image's bytes before the data).
std::vector<uint8_t> serialize_npy(const NpyArray& a);
std::vector<uint8_t> serialize_npy_header(const NpyArray& a);

NpyArray load_npy(const std::filesystem::path& path);
// All members of an .npz (stored or deflated), keyed by name without ".npy". With `only`
// non-empty, just those members are parsed (others are skipped unread, so an unsupported
// member elsewhere in the archive does not matter); names in `only` that are absent are
// simply missing from the result.
NpyMap load_npz(const std::filesystem::path& path, std::span<const std::string> only = {});
// Writes an .npz like numpy.savez (compress=false) or savez_compressed (compress=true),
// atomically (teach/core/atomic_file.h: temp file + rename; the old file survives any error).
// Members named in `stored` are stored uncompressed either way (so they can be read in place).
// An .npz of stored members in memory (no plugin): what write_npz writes uncompressed.
std::string npz_bytes(const NpyMap& arrays, const std::string& label);
void write_npz(const std::filesystem::path& path, const NpyMap& arrays, bool compress,
               std::span<const std::string> stored = {});

}  // namespace teach::formats
