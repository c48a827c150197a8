// The safetensors file format (https://github.com/huggingface/safetensors): an 8-byte
// little-endian header length N, N bytes of JSON {"name": {"dtype", "shape", "data_offsets":
// [begin, end]}, ..., "__metadata__": {string: string}}, then the raw little-endian tensor
// bytes, offsets relative to the end of the header. Read through mmap (no copy); every check
// the format implies is made before any tensor is handed out: header size, JSON, dtypes,
// shapes against byte counts (with overflow checks), offsets inside the file, no holes or
// overlaps. Each failure is a one-line teach::Error naming the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "teach/core/input_file.h"
#include "teach/core/mapped_file.h"

namespace teach::formats {

enum class DType { f64, f32, f16, bf16, i64, i32, i16, i8, u8, boolean };
std::string_view dtype_name(DType t);  // "F32", ...
size_t dtype_size(DType t);

struct TensorView {
  DType dtype = DType::f32;
  std::vector<int64_t> shape;
  const void* data = nullptr;  // aligned for its dtype
  size_t nbytes = 0;
  int64_t numel() const;
};

class SafeTensors {
 public:
  static SafeTensors open(const std::filesystem::path& path, InputKind kind = InputKind::model);
  // From bytes already in memory (kept alive by `owner` when given; the fuzz target passes none
  // and reads nothing after the call returns).
  static SafeTensors parse(std::string_view bytes, const std::string& name,
                           std::shared_ptr<const void> owner = nullptr);

  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  const std::map<std::string, TensorView>& tensors() const { return tensors_; }
  bool contains(const std::string& name) const { return tensors_.count(name) != 0; }
  // The tensor `name` as float32 of exactly `shape`; a one-line error if missing or different.
  const float* f32(const std::string& name, const std::vector<int64_t>& shape) const;
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::map<std::string, std::string> metadata_;
  std::map<std::string, TensorView> tensors_;
  std::shared_ptr<const void> owner_;            // the mapping or buffer the views point into
  std::vector<std::unique_ptr<char[]>> copies_;  // misaligned tensors, copied
};

struct TensorData {
  std::string name;
  DType dtype = DType::f32;
  std::vector<int64_t> shape;
  std::string_view bytes;  // numel * dtype_size bytes
};

// The file image: tensors in the order given (names must be unique), the header padded with
// spaces so that the data starts on an 8-byte boundary.
std::string serialize_safetensors(const std::vector<TensorData>& tensors,
                                  const std::map<std::string, std::string>& metadata);
// serialize_safetensors written atomically.
void write_safetensors(const std::filesystem::path& path, const std::vector<TensorData>& tensors,
                       const std::map<std::string, std::string>& metadata);

}  // namespace teach::formats
