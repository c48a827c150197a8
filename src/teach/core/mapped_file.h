// A regular file mapped read-only into memory. Pages come from the page cache on first touch
// (cheap: the kernel maps neighbouring pages too), so weights read this way cost a fraction of
// copying them into fresh memory, and processes share them.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "teach/core/input_file.h"

namespace teach {

class MappedFile {
 public:
  // A regular file within its kind's limit (teach/core/input_file.h), named by it in errors.
  static std::shared_ptr<const MappedFile> open(const std::filesystem::path& path, InputKind kind);
  // Several files mapped back to back into one contiguous range (tfjs weight shards), so that
  // a tensor that straddles two files is contiguous too. Every file but the last must be a
  // whole number of pages; otherwise the files are read into one buffer instead. `check_total`
  // sees the files' total size before anything is mapped or read (and may throw).
  static std::shared_ptr<const MappedFile> open_concatenated(const std::vector<std::filesystem::path>& paths,
                                                             InputKind kind,
                                                             const std::function<void(size_t)>& check_total = {});
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const char* data() const { return data_; }
  size_t size() const { return size_; }
  std::string_view bytes() const { return {data_, size_}; }

 private:
  MappedFile() = default;
  const char* data_ = nullptr;
  size_t size_ = 0;
  size_t mapped_ = 0;  // bytes of the mapping (0: data_ is owned_)
  std::string owned_;
};

}  // namespace teach
