// Files written by Python's torch.save (PyTorch >= 1.6, the zip format): a zip archive holding
// <name>/data.pkl (a pickle of the saved object) and <name>/data/<key> (the raw little-endian
// bytes of each storage). Used for the authors' Lightning checkpoint, their feature statistics
// (rfeats_mean.pt) and DistilBERT's pytorch_model.bin.
//
// LibTorch cannot read these in general (1.13's torch::pickle_load turns an OrderedDict, the
// type of every state_dict, into None and knows no torch._utils._rebuild_parameter), so this is
// a small pickle machine of its own: protocols 2-5, no code run. Classes it does not know
// (Lightning's AttributeDict, OmegaConf's DictConfig, ...) become opaque objects that keep
// their constructor arguments; dicts, lists, tuples, numbers, strings and tensors are values.
// Tensors rebuilt by torch._utils._rebuild_tensor_v2 / _rebuild_parameter refer to a storage,
// whose bytes are read only when asked for. Every failure is a one-line teach::Error.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "teach/core/input_file.h"
#include "teach/formats/safetensors.h"  // DType

namespace teach::formats {

struct PickleValue;
using PicklePtr = std::shared_ptr<PickleValue>;

struct TorchTensor {
  DType dtype = DType::f32;
  std::string storage;  // the storage's key (its member data/<key>)
  int64_t storage_numel = 0;
  int64_t offset = 0;  // in elements
  std::vector<int64_t> shape, stride;
  int64_t numel() const;
};

struct PickleValue {
  enum class Kind : uint8_t {
    none,
    boolean,
    integer,
    real,
    string,
    bytes,
    list,
    tuple,
    dict,
    storage,
    tensor,
    global,
    object
  };
  Kind kind = Kind::none;
  int64_t i = 0;                                         // boolean, integer
  double f = 0;                                          // real
  std::string s;                                         // string, bytes; global and object: "module.name"
  std::vector<PicklePtr> items;                          // list, tuple; object: its arguments
  std::vector<std::pair<PicklePtr, PicklePtr>> entries;  // dict, in order; object: its items (dict subclasses)
  PicklePtr state;                                       // object: what BUILD gave it
  TorchTensor tensor;                                    // storage (key, dtype, numel), tensor

  PickleValue() = default;
  PickleValue(const PickleValue&) = delete;
  PickleValue& operator=(const PickleValue&) = delete;
  // Frees the values below without recursion: a crafted pickle can nest deeper than the stack.
  ~PickleValue();

  // The value of a string key of a dict or of an object's items (Lightning's AttributeDict is
  // a dict subclass), or null.
  const PickleValue* get(std::string_view key) const;
  // The first integer under `key` anywhere below (dicts, objects' items, arguments and state;
  // hyper_parameters nest), or null.
  const PickleValue* find_int(std::string_view key) const;
  std::string describe() const;  // "a dict", "an integer", ...
};

// Runs a pickle (data.pkl); `where` names the file in errors.
PicklePtr unpickle(std::string_view bytes, const std::string& where);

class TorchArchive {
 public:
  // Reads and unpickles data.pkl; storages come later. A file that is not a zip (torch.save
  // before 1.6, or something else) is refused with what to do.
  static TorchArchive open(const std::filesystem::path& path, InputKind kind);

  const PickleValue& root() const { return *root_; }
  const std::string& name() const { return where_; }

  // The tensors of a dict whose keys are strings and values tensors (a state_dict), in order.
  // Other values are refused, naming the key.
  std::vector<std::pair<std::string, const TorchTensor*>> tensor_dict(const PickleValue& dict,
                                                                      const std::string& what) const;
  // Reads the storages of these tensors (one pass over the archive), checking each tensor lies
  // inside its storage.
  void load(const std::vector<const TorchTensor*>& tensors);
  // A loaded floating-point tensor as contiguous float32 of exactly `shape`, `what` naming it.
  std::vector<float> f32(const TorchTensor& t, const std::vector<int64_t>& shape, const std::string& what) const;

 private:
  std::filesystem::path path_;
  std::string where_, prefix_;  // prefix_: the archive's folder inside the zip ("archive/")
  InputKind kind_ = InputKind::torch_archive;
  PicklePtr root_;
  std::map<std::string, std::vector<uint8_t>> storages_;
};

std::string shape_text(const std::vector<int64_t>& shape);  // "[2, 3]"

}  // namespace teach::formats
