#include "teach/formats/torch_archive.h"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include "teach/core/error.h"
#include "teach/formats/zip_archive.h"

namespace teach::formats {
namespace {

using Kind = PickleValue::Kind;

PicklePtr make(Kind k) {
  auto v = std::make_shared<PickleValue>();
  v->kind = k;
  return v;
}

// Storage classes of torch.save's persistent ids and what their bytes hold.
bool storage_dtype(const std::string& cls, DType* t) {
  static const std::map<std::string, DType> kTypes = {
      {"torch.FloatStorage", DType::f32},     {"torch.DoubleStorage", DType::f64}, {"torch.HalfStorage", DType::f16},
      {"torch.BFloat16Storage", DType::bf16}, {"torch.LongStorage", DType::i64},   {"torch.IntStorage", DType::i32},
      {"torch.ShortStorage", DType::i16},     {"torch.CharStorage", DType::i8},    {"torch.ByteStorage", DType::u8},
      {"torch.BoolStorage", DType::boolean}};
  const auto it = kTypes.find(cls);
  if (it == kTypes.end()) return false;
  *t = it->second;
  return true;
}

// The pickle machine: a stack, marks and a memo, as in Python's pickle.py, without running code.
class Unpickler {
 public:
  Unpickler(std::string_view b, const std::string& where) : b_(b), where_(where) {}

  PicklePtr run() {
    while (true) {
      const uint8_t op = u8();
      switch (op) {
        case 0x80:
          u8();
          break;  // PROTO
        case 0x95:
          take(8);
          break;  // FRAME: a length hint
        case '(':
          marks_.push_back(stack_.size());
          break;
        case '.':
          return pop();  // STOP
        case '0':
          pop();
          break;  // POP
        case '1':
          pop_mark();
          break;  // POP_MARK
        case '2':
          push(top());
          break;  // DUP
        case 'N':
          push(make(Kind::none));
          break;
        case 0x88:
          push(boolean(true));
          break;  // NEWTRUE
        case 0x89:
          push(boolean(false));
          break;  // NEWFALSE
        case 'J':
          push(integer(int32_t(le(4))));
          break;  // BININT
        case 'K':
          push(integer(int64_t(le(1))));
          break;  // BININT1
        case 'M':
          push(integer(int64_t(le(2))));
          break;  // BININT2
        case 0x8a:
          push(long_int(u8()));
          break;  // LONG1
        case 0x8b:
          push(long_int(le(4)));
          break;     // LONG4
        case 'G': {  // BINFLOAT: big-endian double
          uint64_t bits = 0;
          for (unsigned char c : take(8)) bits = bits << 8 | c;
          auto v = make(Kind::real);
          std::memcpy(&v->f, &bits, 8);
          push(v);
          break;
        }
        case 'X':
          push(text(Kind::string, le(4)));
          break;  // BINUNICODE
        case 0x8c:
          push(text(Kind::string, u8()));
          break;  // SHORT_BINUNICODE
        case 0x8d:
          push(text(Kind::string, le(8)));
          break;  // BINUNICODE8
        case 'T':
          push(text(Kind::string, le(4)));
          break;  // BINSTRING (Python 2 str)
        case 'U':
          push(text(Kind::string, u8()));
          break;  // SHORT_BINSTRING
        case 'B':
          push(text(Kind::bytes, le(4)));
          break;  // BINBYTES
        case 'C':
          push(text(Kind::bytes, u8()));
          break;  // SHORT_BINBYTES
        case 0x8e:
          push(text(Kind::bytes, le(8)));
          break;  // BINBYTES8
        case 0x96:
          push(text(Kind::bytes, le(8)));
          break;  // BYTEARRAY8
        case ')':
          push(make(Kind::tuple));
          break;  // EMPTY_TUPLE
        case ']':
          push(make(Kind::list));
          break;  // EMPTY_LIST
        case '}':
          push(make(Kind::dict));
          break;  // EMPTY_DICT
        case 0x8f:
          push(make(Kind::list));
          break;  // EMPTY_SET (kept as a list)
        case 0x85:
          push(tuple(1));
          break;  // TUPLE1
        case 0x86:
          push(tuple(2));
          break;  // TUPLE2
        case 0x87:
          push(tuple(3));
          break;     // TUPLE3
        case 't': {  // TUPLE
          auto v = make(Kind::tuple);
          v->items = pop_mark();
          push(v);
          break;
        }
        case 'l': {  // LIST
          auto v = make(Kind::list);
          v->items = pop_mark();
          push(v);
          break;
        }
        case 0x91: {  // FROZENSET
          auto v = make(Kind::list);
          v->items = pop_mark();
          push(v);
          break;
        }
        case 'd': {  // DICT
          auto v = make(Kind::dict);
          set_items(*v, pop_mark());
          push(v);
          break;
        }
        case 'a': {  // APPEND
          auto x = pop();
          container(top()).items.push_back(x);
          break;
        }
        case 'e':     // APPENDS
        case 0x90: {  // ADDITEMS
          auto xs = pop_mark();
          auto& c = container(top()).items;
          c.insert(c.end(), xs.begin(), xs.end());
          break;
        }
        case 's': {  // SETITEM
          auto v = pop(), k = pop();
          mapping(top()).entries.emplace_back(k, v);
          break;
        }
        case 'u': {  // SETITEMS
          auto xs = pop_mark();
          set_items(mapping(top()), xs);
          break;
        }
        case 'q':
          memo(u8()) = top();
          break;  // BINPUT
        case 'r':
          memo(le(4)) = top();
          break;  // LONG_BINPUT
        case 0x94:
          memo(memo_.size()) = top();
          break;  // MEMOIZE
        case 'h':
          push(recall(u8()));
          break;  // BINGET
        case 'j':
          push(recall(le(4)));
          break;     // LONG_BINGET
        case 'c': {  // GLOBAL: "module\nname\n"
          const std::string module = line(), name = line();
          push(global(module + "." + name));
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          auto name = pop(), module = pop();
          if (name->kind != Kind::string || module->kind != Kind::string) fail("STACK_GLOBAL of non-strings");
          push(global(module->s + "." + name->s));
          break;
        }
        case 'R': {  // REDUCE
          auto args = pop(), f = pop();
          push(call(*f, *args));
          break;
        }
        case 0x81: {  // NEWOBJ
          auto args = pop(), cls = pop();
          push(call(*cls, *args));
          break;
        }
        case 0x92: {  // NEWOBJ_EX
          pop();      // kwargs
          auto args = pop(), cls = pop();
          push(call(*cls, *args));
          break;
        }
        case 'b': {  // BUILD
          auto state = pop();
          if (top()->kind == Kind::object) top()->state = state;
          break;
        }
        case 'Q':
          push(persistent(*pop()));
          break;  // BINPERSID
        default:
          fail("unsupported pickle opcode 0x" + hex(op) + " (not written by torch.save?)");
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(where_ + ": " + what + " at byte " + std::to_string(pos_) + " of its pickle");
  }
  static std::string hex(uint8_t c) {
    const char* d = "0123456789abcdef";
    return {d[c >> 4], d[c & 15]};
  }
  std::string_view take(uint64_t n) {
    if (n > b_.size() - pos_) fail("the pickle ends early (truncated file?)");
    const auto s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  uint8_t u8() { return uint8_t(take(1)[0]); }
  uint64_t le(int n) {
    const auto s = take(uint64_t(n));
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = v << 8 | uint8_t(s[i]);
    return v;
  }
  std::string line() {
    const size_t end = b_.find('\n', pos_);
    if (end == std::string_view::npos) fail("the pickle ends early (truncated file?)");
    std::string s(b_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return s;
  }
  static PicklePtr boolean(bool b) {
    auto v = make(Kind::boolean);
    v->i = b;
    return v;
  }
  static PicklePtr integer(int64_t i) {
    auto v = make(Kind::integer);
    v->i = i;
    return v;
  }
  static PicklePtr global(std::string name) {
    auto v = make(Kind::global);
    v->s = std::move(name);
    return v;
  }
  PicklePtr long_int(uint64_t n) {
    if (n > 8) fail("an integer of " + std::to_string(n) + " bytes");
    const auto s = take(n);
    uint64_t v = 0;
    for (size_t i = n; i-- > 0;) v = v << 8 | uint8_t(s[i]);
    if (n > 0 && n < 8 && (uint8_t(s[n - 1]) & 0x80)) v |= ~uint64_t(0) << (8 * n);  // sign-extend
    return integer(int64_t(v));
  }
  PicklePtr text(Kind k, uint64_t n) {
    auto v = make(k);
    v->s = std::string(take(n));
    return v;
  }
  void push(PicklePtr v) {
    if (stack_.size() >= kMaxStack) fail("a pickle stack over " + std::to_string(kMaxStack) + " values");
    stack_.push_back(std::move(v));
  }
  PicklePtr pop() {
    if (stack_.size() <= (marks_.empty() ? 0 : marks_.back())) fail("a pickle stack underflow");
    auto v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  const PicklePtr& top() {
    if (stack_.size() <= (marks_.empty() ? 0 : marks_.back())) fail("a pickle stack underflow");
    return stack_.back();
  }
  std::vector<PicklePtr> pop_mark() {
    if (marks_.empty()) fail("a pickle without its mark");
    const size_t m = marks_.back();
    marks_.pop_back();
    std::vector<PicklePtr> out(std::make_move_iterator(stack_.begin() + std::ptrdiff_t(m)),
                               std::make_move_iterator(stack_.end()));
    stack_.resize(m);
    return out;
  }
  PicklePtr tuple(size_t n) {
    auto v = make(Kind::tuple);
    v->items.resize(n);
    for (size_t i = n; i-- > 0;) v->items[i] = pop();
    return v;
  }
  PicklePtr& memo(uint64_t i) {
    if (i >= kMaxMemo) fail("a memo index over " + std::to_string(kMaxMemo));
    return memo_[i];
  }
  PicklePtr recall(uint64_t i) {
    const auto it = memo_.find(i);
    if (it == memo_.end() || !it->second) fail("a memo entry that was never stored");
    return it->second;
  }
  PickleValue& container(const PicklePtr& v) {
    if (v->kind != Kind::list && v->kind != Kind::object) fail("APPEND to " + v->describe());
    return *v;
  }
  PickleValue& mapping(const PicklePtr& v) {
    if (v->kind != Kind::dict && v->kind != Kind::object) fail("SETITEM on " + v->describe());
    return *v;
  }
  void set_items(PickleValue& d, const std::vector<PicklePtr>& xs) {
    if (xs.size() % 2) fail("SETITEMS with an odd number of values");
    for (size_t i = 0; i < xs.size(); i += 2) d.entries.emplace_back(xs[i], xs[i + 1]);
  }
  const std::vector<PicklePtr>& args_of(const PickleValue& args, size_t at_least, const std::string& f) {
    if (args.kind != Kind::tuple || args.items.size() < at_least)
      fail(f + " called with " + args.describe() + " instead of " + std::to_string(at_least) + " arguments");
    return args.items;
  }
  std::vector<int64_t> ints(const PickleValue& v, const std::string& what) {
    if (v.kind != Kind::tuple && v.kind != Kind::list) fail(what + " is " + v.describe());
    std::vector<int64_t> out;
    for (const auto& x : v.items) {
      if (x->kind != Kind::integer || x->i < 0) fail(what + " holds " + x->describe());
      out.push_back(x->i);
    }
    return out;
  }
  // What calling the global f (REDUCE, NEWOBJ) gives: tensors and dicts are rebuilt, anything
  // else stays an object with its arguments.
  PicklePtr call(const PickleValue& f, const PickleValue& args) {
    if (f.kind != Kind::global) fail("a call of " + f.describe());
    const std::string& name = f.s;
    if (name == "torch._utils._rebuild_tensor_v2" || name == "torch._utils._rebuild_tensor") {
      const auto& a = args_of(args, 4, name);
      if (a[0]->kind != Kind::storage) fail(name + " of " + a[0]->describe());
      if (a[1]->kind != Kind::integer || a[1]->i < 0) fail(name + " with a bad storage offset");
      auto t = make(Kind::tensor);
      t->tensor = a[0]->tensor;
      t->tensor.offset = a[1]->i;
      t->tensor.shape = ints(*a[2], "a tensor's size");
      t->tensor.stride = ints(*a[3], "a tensor's stride");
      if (t->tensor.shape.size() != t->tensor.stride.size()) fail("a tensor whose size and stride differ in rank");
      return t;
    }
    if (name == "torch._utils._rebuild_parameter" || name == "torch._utils._rebuild_parameter_with_state") {
      const auto& a = args_of(args, 1, name);
      if (a[0]->kind != Kind::tensor) fail(name + " of " + a[0]->describe());
      return a[0];
    }
    if (name == "collections.OrderedDict" || name == "builtins.dict") return make(Kind::dict);
    if (name == "builtins.set" || name == "builtins.frozenset" || name == "builtins.list") {
      auto v = make(Kind::list);
      if (args.kind == Kind::tuple && !args.items.empty() && args.items[0]->kind == Kind::list)
        v->items = args.items[0]->items;
      return v;
    }
    auto v = make(Kind::object);
    v->s = name;
    if (args.kind == Kind::tuple) v->items = args.items;
    return v;
  }
  // torch.save's persistent id of a storage: ("storage", class, key, location, numel).
  PicklePtr persistent(const PickleValue& pid) {
    if (pid.kind != Kind::tuple || pid.items.size() < 5 || pid.items[0]->kind != Kind::string ||
        pid.items[0]->s != "storage")
      fail("a persistent id that is not a torch storage");
    const auto& a = pid.items;
    auto v = make(Kind::storage);
    if (a[1]->kind != Kind::global || !storage_dtype(a[1]->s, &v->tensor.dtype))
      fail("a storage of type " + (a[1]->kind == Kind::global ? a[1]->s : a[1]->describe()));
    if (a[2]->kind != Kind::string || a[2]->s.empty() || a[2]->s.find('/') != std::string::npos)
      fail("a storage with a bad key");
    if (a[4]->kind != Kind::integer || a[4]->i < 0) fail("a storage with a bad size");
    v->tensor.storage = a[2]->s;
    v->tensor.storage_numel = a[4]->i;
    return v;
  }

  static constexpr size_t kMaxStack = 1 << 20, kMaxMemo = 1 << 24;
  std::string_view b_;
  const std::string& where_;
  size_t pos_ = 0;
  std::vector<PicklePtr> stack_;
  std::vector<size_t> marks_;
  std::map<uint64_t, PicklePtr> memo_;
};

const PickleValue* find_int_in(const PickleValue& v, std::string_view key, int depth) {
  if (depth > 32) return nullptr;  // hyper_parameters nest a few levels, never this deep
  for (const auto& [k, x] : v.entries) {
    if (k->kind == Kind::string && k->s == key && x->kind == Kind::integer) return x.get();
    if (auto* r = find_int_in(*x, key, depth + 1)) return r;
  }
  for (const auto& x : v.items)
    if (auto* r = find_int_in(*x, key, depth + 1)) return r;
  if (v.state) return find_int_in(*v.state, key, depth + 1);
  return nullptr;
}

// float32 of one element of a floating-point storage.
float element(const uint8_t* p, DType t) {
  switch (t) {
    case DType::f32: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case DType::f64: {
      double d;
      std::memcpy(&d, p, 8);
      return float(d);
    }
    case DType::bf16: {
      const uint32_t bits = uint32_t(p[0] | p[1] << 8) << 16;
      float f;
      std::memcpy(&f, &bits, 4);
      return f;
    }
    default: {  // f16
      const uint32_t h = uint32_t(p[0] | p[1] << 8), sign = (h >> 15) << 31, e = (h >> 10) & 31, m = h & 1023;
      float f;
      if (e == 0)
        f = std::ldexp(float(m), -24);
      else if (e == 31)
        f = m ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
      else
        f = std::ldexp(float(m | 1024), int(e) - 25);
      return sign ? -f : f;
    }
  }
}

}  // namespace

int64_t TorchTensor::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::string shape_text(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

const PickleValue* PickleValue::get(std::string_view key) const {
  for (const auto& [k, v] : entries)
    if (k->kind == Kind::string && k->s == key) return v.get();
  return nullptr;
}

const PickleValue* PickleValue::find_int(std::string_view key) const { return find_int_in(*this, key, 0); }

std::string PickleValue::describe() const {
  switch (kind) {
    case Kind::none:
      return "None";
    case Kind::boolean:
      return "a boolean";
    case Kind::integer:
      return "an integer";
    case Kind::real:
      return "a float";
    case Kind::string:
      return "a string";
    case Kind::bytes:
      return "bytes";
    case Kind::list:
      return "a list";
    case Kind::tuple:
      return "a tuple";
    case Kind::dict:
      return "a dict";
    case Kind::storage:
      return "a storage";
    case Kind::tensor:
      return "a tensor";
    case Kind::global:
      return "the class " + s;
    case Kind::object:
      return "an object of " + s;
  }
  return "?";
}

PickleValue::~PickleValue() {
  // The outermost value being freed drains a list of the values below it; the ones it frees
  // add their own children to that list instead of freeing them in a nested call.
  static thread_local std::vector<PicklePtr>* pending = nullptr;
  std::vector<PicklePtr> local;
  const bool outermost = pending == nullptr;
  if (outermost) pending = &local;
  for (auto& x : items) pending->push_back(std::move(x));
  for (auto& [k, v] : entries) {
    pending->push_back(std::move(k));
    pending->push_back(std::move(v));
  }
  if (state) pending->push_back(std::move(state));
  if (!outermost) return;
  while (!local.empty()) {
    PicklePtr p = std::move(local.back());
    local.pop_back();
    p.reset();  // may push its children onto `local`
  }
  pending = nullptr;
}

PicklePtr unpickle(std::string_view bytes, const std::string& where) { return Unpickler(bytes, where).run(); }

TorchArchive TorchArchive::open(const std::filesystem::path& path, InputKind kind) {
  TorchArchive a;
  a.path_ = path;
  a.kind_ = kind;
  a.where_ = std::string(input_limit(kind).what) + " " + path.string();
  {
    InputFile f(path, kind);  // regular, within the limit; then the magic
    char magic[4] = {};
    if (::pread(f.fd(), magic, 4, 0) != 4 || std::memcmp(magic, "PK\3\4", 4) != 0)
      throw Error(a.where_ + ": not a zip archive (torch.save before PyTorch 1.6 wrote another format: " +
                  "load and save it again with a newer torch, or use model.safetensors)");
  }
  std::string pkl;
  auto members = formats::read_zip(
      path,
      [&](const std::string& n) {
        return n.size() >= 9 && n.compare(n.size() - 9, 9, "/data.pkl") == 0 && n.find('/') == n.size() - 9;
      },
      [&](const std::string& n) { return a.where_ + ": " + n; });
  for (auto& m : members)
    if (m.read) {
      if (!a.prefix_.empty()) throw Error(a.where_ + ": two data.pkl members");
      a.prefix_ = m.name.substr(0, m.name.size() - 8);
      pkl.assign(m.bytes.begin(), m.bytes.end());
    }
  if (a.prefix_.empty()) throw Error(a.where_ + ": no data.pkl (not written by torch.save?)");
  a.root_ = unpickle(pkl, a.where_);
  return a;
}

std::vector<std::pair<std::string, const TorchTensor*>> TorchArchive::tensor_dict(const PickleValue& dict,
                                                                                  const std::string& what) const {
  if (dict.kind != Kind::dict) throw Error(where_ + ": " + what + " is " + dict.describe() + ", not a dict");
  std::vector<std::pair<std::string, const TorchTensor*>> out;
  for (const auto& [k, v] : dict.entries) {
    if (k->kind != Kind::string) throw Error(where_ + ": " + what + " has a key that is " + k->describe());
    if (v->kind != Kind::tensor)
      throw Error(where_ + ": " + what + " '" + k->s + "' is " + v->describe() + ", not a tensor");
    out.emplace_back(k->s, &v->tensor);
  }
  return out;
}

void TorchArchive::load(const std::vector<const TorchTensor*>& tensors) {
  std::set<std::string> want;
  for (const auto* t : tensors)
    if (!storages_.count(t->storage)) want.insert(prefix_ + "data/" + t->storage);
  if (want.empty()) return;
  auto members = formats::read_zip(
      path_, [&](const std::string& n) { return want.count(n) != 0; },
      [&](const std::string& n) { return where_ + ": " + n; });
  for (auto& m : members)
    if (m.read) storages_[m.name.substr(prefix_.size() + 5)] = std::move(m.bytes);
  for (const auto* t : tensors) {
    const auto it = storages_.find(t->storage);
    if (it == storages_.end()) throw Error(where_ + ": storage " + t->storage + " is missing (truncated file?)");
    const uint64_t esize = dtype_size(t->dtype);
    if (uint64_t(t->storage_numel) > it->second.size() / esize)
      throw Error(where_ + ": storage " + t->storage + " holds " + std::to_string(it->second.size()) +
                  " bytes, not the " + std::to_string(t->storage_numel) + " elements it claims (truncated file?)");
    // The furthest element the tensor reaches must lie inside its storage.
    uint64_t last = uint64_t(t->offset);
    bool empty = false;
    for (size_t d = 0; d < t->shape.size(); ++d) {
      if (t->shape[d] == 0) empty = true;
      if (t->shape[d] > 0 && uint64_t(t->stride[d]) > (uint64_t(1) << 40) / uint64_t(t->shape[d]))
        throw Error(where_ + ": a tensor of storage " + t->storage + " has strides out of range");
      last += uint64_t(t->shape[d] > 0 ? t->shape[d] - 1 : 0) * uint64_t(t->stride[d]);
    }
    if (!empty && last >= uint64_t(t->storage_numel))
      throw Error(where_ + ": a tensor of shape " + shape_text(t->shape) + " reaches past its storage " + t->storage);
  }
}

std::vector<float> TorchArchive::f32(const TorchTensor& t, const std::vector<int64_t>& shape,
                                     const std::string& what) const {
  if (t.shape != shape)
    throw Error(where_ + ": " + what + " has shape " + shape_text(t.shape) + ", not " + shape_text(shape));
  if (t.dtype != DType::f32 && t.dtype != DType::f64 && t.dtype != DType::f16 && t.dtype != DType::bf16)
    throw Error(where_ + ": " + what + " is " + std::string(dtype_name(t.dtype)) + ", not floating point");
  const auto it = storages_.find(t.storage);
  if (it == storages_.end()) throw Error(where_ + ": " + what + " was not loaded");
  const uint8_t* base = it->second.data();
  const size_t es = dtype_size(t.dtype);
  std::vector<float> out(size_t(t.numel()));
  std::vector<int64_t> idx(shape.size(), 0);
  for (size_t n = 0; n < out.size(); ++n) {
    int64_t off = t.offset;
    for (size_t d = 0; d < idx.size(); ++d) off += idx[d] * t.stride[d];
    out[n] = element(base + size_t(off) * es, t.dtype);
    for (size_t d = idx.size(); d-- > 0;) {
      if (++idx[d] < shape[d]) break;
      idx[d] = 0;
    }
  }
  return out;
}

}  // namespace teach::formats
