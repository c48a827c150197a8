#include "teach/data/dataset.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <mutex>
#include <set>

#include "teach/core/error.h"
#include "teach/formats/npy.h"
#include "teach/formats/zip_archive.h"

namespace teach::data {

// The stored rot6d and trans members of a dataset file, read in place through libzip: what
// FrameStorage::in_file keeps instead of the arrays (one open archive; reads are serialized).
class FrameFile {
 public:
  enum Which { rot6d, trans };
  static constexpr int64_t kWidth[2] = {22 * 6, 3};

  // nullptr when either member is compressed (or absent: parse_dataset's checks then say so).
  static std::shared_ptr<FrameFile> open(const std::filesystem::path& path, const std::string& file) {
    auto f = std::make_shared<FrameFile>();
    for (Which w : {rot6d, trans}) {
      const std::string name = w == rot6d ? "rot6d" : "trans", label = file + ":" + name;
      auto zip = formats::open_stored_member(path, name + ".npy", label);
      if (!zip) return nullptr;
      std::vector<uint8_t> head(size_t(std::min<uint64_t>(zip->size(), 12)));
      zip->read(0, head.data(), head.size());
      head.resize(std::min<uint64_t>(zip->size(), formats::npy_header_size(head, label)));
      zip->read(0, head.data(), head.size());
      Member& m = f->m_[w];
      m.header = formats::read_npy_header(head, label, m.offset);
      if (m.header.dtype != formats::NpyType::f4) throw Error("dataset " + file + ": " + name + " must be float32");
      if (zip->size() - m.offset != m.header.bytes())
        throw Error(label + ": the member holds " + std::to_string(zip->size() - m.offset) +
                    " data bytes where its shape needs " + std::to_string(m.header.bytes()));
      m.zip = std::move(zip);
    }
    return f;
  }

  const std::vector<int64_t>& shape(Which w) const { return m_[w].header.shape; }
  int64_t frames() const { return m_[trans].header.shape.empty() ? 0 : m_[trans].header.shape[0]; }

  void read(Which w, int64_t first, int64_t n, float* dst) const {
    read_floats(w, first * kWidth[w], n * kWidth[w], dst);
  }

  // Folds the member's .npy image (as serialize_npy lays it out) into the FNV-1a hash `h`,
  // checking that every value is finite, in one pass over the file.
  uint64_t hash_and_check(Which w, uint64_t h, const std::string& file) const {
    const auto header = formats::serialize_npy_header(m_[w].header);
    h = fnv1a64(header.data(), header.size(), h);
    const int64_t total = int64_t(m_[w].header.bytes() / sizeof(float));
    std::vector<float> buf(size_t(1) << 18);
    for (int64_t at = 0; at < total; at += int64_t(buf.size())) {
      const int64_t n = std::min<int64_t>(int64_t(buf.size()), total - at);
      read_floats(w, at, n, buf.data());
      h = fnv1a64(buf.data(), size_t(n) * sizeof(float), h);
      for (int64_t i = 0; i < n; ++i)
        if (!std::isfinite(buf[size_t(i)]))
          throw Error("dataset " + file + ": " + (w == rot6d ? "rot6d" : "trans") + " holds non-finite values");
    }
    return h;
  }

 private:
  // Floats [first, first + n) of a member's data.
  void read_floats(Which w, int64_t first, int64_t n, float* dst) const {
    static_assert(std::endian::native == std::endian::little, "the members are little-endian float32");
    std::lock_guard lock(mu_);
    m_[w].zip->read(m_[w].offset + uint64_t(first) * sizeof(float), dst, uint64_t(n) * sizeof(float));
  }

  struct Member {
    std::unique_ptr<formats::StoredZipMember> zip;
    formats::NpyArray header;  // dtype and shape, no data
    size_t offset = 0;
  };
  Member m_[2];
  mutable std::mutex mu_;
};

namespace {

constexpr int64_t kMaxItems = int64_t(1) << 31;
// Every member but the frames'.
const std::vector<std::string> kIndexMembers = {
    "clip_name",    "clip_text",    "clip_source", "clip_start",      "clip_frames", "clip_val",
    "seg_clip",     "seg_begin",    "seg_end",     "seg_text",        "pair_clip",   "pair_a_begin",
    "pair_t_begin", "pair_b_begin", "pair_b_end",  "pair_transition", "pair_text_a", "pair_text_b",
    "pair_source",  "pair_weight",  "feat_mean",   "feat_std",        "fps",         "meta"};

// FNV-1a over every member but meta in name order: from `m`, and the frames from `frames` when set.
uint64_t checksum(const formats::NpyMap& m, const FrameFile* frames, const std::string& file) {
  std::set<std::string> names;
  for (const auto& [name, a] : m)
    if (name != "meta") names.insert(name);
  if (frames) names.insert({"rot6d", "trans"});
  uint64_t h = fnv1a64("teach", 5);
  for (const auto& name : names) {
    h = fnv1a64(name.data(), name.size(), h);
    if (frames && (name == "rot6d" || name == "trans")) {
      h = frames->hash_and_check(name == "rot6d" ? FrameFile::rot6d : FrameFile::trans, h, file);
    } else {
      const auto bytes = formats::serialize_npy(m.at(name));
      h = fnv1a64(bytes.data(), bytes.size(), h);
    }
  }
  return h;
}

Dataset parse(const formats::NpyMap& m, const std::string& file, std::shared_ptr<const FrameFile> frames);

template <typename T, typename F>
std::vector<T> column(const std::vector<DatasetPair>& v, F f) {
  std::vector<T> out;
  out.reserve(v.size());
  for (const auto& p : v) out.push_back(static_cast<T>(f(p)));
  return out;
}

const formats::NpyArray& member(const formats::NpyMap& m, const std::string& name, const std::string& file) {
  auto it = m.find(name);
  if (it == m.end()) throw Error("dataset " + file + ": missing member '" + name + "'");
  return it->second;
}

void expect_shape(const formats::NpyArray& a, const std::vector<int64_t>& shape, const std::string& file) {
  if (a.shape != shape) {
    std::string want, got;
    for (auto s : shape) want += std::to_string(s) + ",";
    for (auto s : a.shape) got += std::to_string(s) + ",";
    throw Error("dataset " + file + ": member '" + a.name + "' has shape (" + got + ") where (" + want +
                ") is expected");
  }
}

}  // namespace

uint64_t fnv1a64(const void* data, size_t n, uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

uint64_t dataset_checksum(const formats::NpyMap& m) { return checksum(m, nullptr, ""); }

int64_t Dataset::total_frames() const {
  return frame_file ? frame_file->frames() : static_cast<int64_t>(trans.size() / 3);
}

void Dataset::read_frames(int64_t first, int64_t n, float* rot, float* tr) const {
  if (first < 0 || n < 0 || first + n > total_frames()) throw Error("dataset: frame range out of range");
  if (frame_file) {
    frame_file->read(FrameFile::rot6d, first, n, rot);
    frame_file->read(FrameFile::trans, first, n, tr);
    return;
  }
  std::memcpy(rot, rot6d.data() + first * 132, size_t(n * 132) * sizeof(float));
  std::memcpy(tr, trans.data() + first * 3, size_t(n * 3) * sizeof(float));
}

bool split_is_val(const std::string& clip_name, int val_percent) {
  return int(fnv1a64(clip_name.data(), clip_name.size()) % 100) < val_percent;
}

std::string_view to_string(PairSource s) { return s == PairSource::window ? "window" : "action change"; }

PairSource parse_pair_source(std::string_view s) {
  if (s == "window") return PairSource::window;
  if (s == "action change") return PairSource::action_change;
  throw Error("unknown pair source '" + printable(s) + "' (known: window, action change)");
}

void save_dataset(const std::filesystem::path& path, const Dataset& ds) {
  if (ds.frame_file) throw Error("dataset: its frames are in its file; load it into memory to save it");
  const int64_t C = int64_t(ds.clips.size()), F = ds.total_frames();
  if (int64_t(ds.rot6d.size()) != F * 132) throw Error("dataset: rot6d and trans disagree on the frame count");
  if (ds.mean.size() != 135 || ds.std.size() != 135) throw Error("dataset: statistics must have 135 values");
  formats::NpyMap m;
  std::vector<std::string> names, texts, sources;
  std::vector<int64_t> starts, frames;
  std::vector<uint8_t> val;
  for (const auto& c : ds.clips) {
    names.push_back(c.name), texts.push_back(c.text), sources.push_back(c.source);
    starts.push_back(c.start), frames.push_back(c.frames), val.push_back(c.val);
  }
  m["clip_name"] = formats::NpyArray::from_unicode({C}, names);
  m["clip_text"] = formats::NpyArray::from_unicode({C}, texts);
  m["clip_source"] = formats::NpyArray::from_unicode({C}, sources);
  m["clip_start"] = formats::NpyArray::from_i8({C}, starts);
  m["clip_frames"] = formats::NpyArray::from_i8({C}, frames);
  m["clip_val"] = formats::NpyArray::from_u1({C}, val);
  m["rot6d"] = formats::NpyArray::from_f4({F, 22, 6}, ds.rot6d);
  m["trans"] = formats::NpyArray::from_f4({F, 3}, ds.trans);
  const int64_t S = int64_t(ds.segments.size());
  std::vector<int64_t> sc, sb, se;
  std::vector<std::string> st;
  for (const auto& s : ds.segments)
    sc.push_back(s.clip), sb.push_back(s.begin), se.push_back(s.end), st.push_back(s.text);
  m["seg_clip"] = formats::NpyArray::from_i8({S}, sc);
  m["seg_begin"] = formats::NpyArray::from_i8({S}, sb);
  m["seg_end"] = formats::NpyArray::from_i8({S}, se);
  m["seg_text"] = formats::NpyArray::from_unicode({S}, st);
  const int64_t P = int64_t(ds.pairs.size());
  m["pair_clip"] = formats::NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.clip; }));
  m["pair_a_begin"] = formats::NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.a_begin; }));
  m["pair_t_begin"] = formats::NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.t_begin; }));
  m["pair_b_begin"] = formats::NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.b_begin; }));
  m["pair_b_end"] = formats::NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.b_end; }));
  m["pair_transition"] =
      formats::NpyArray::from_u1({P}, column<uint8_t>(ds.pairs, [](auto& p) { return p.from_transition; }));
  std::vector<std::string> ta, tb;
  for (const auto& p : ds.pairs) ta.push_back(p.text_a), tb.push_back(p.text_b);
  m["pair_text_a"] = formats::NpyArray::from_unicode({P}, ta);
  m["pair_text_b"] = formats::NpyArray::from_unicode({P}, tb);
  std::vector<std::string> psrc;
  for (const auto& p : ds.pairs) psrc.emplace_back(to_string(p.source));
  m["pair_source"] = formats::NpyArray::from_unicode({P}, psrc);
  m["pair_weight"] = formats::NpyArray::from_f8({P}, column<double>(ds.pairs, [](auto& p) { return p.weight; }));
  m["feat_mean"] = formats::NpyArray::from_f8({135}, ds.mean);
  m["feat_std"] = formats::NpyArray::from_f8({135}, ds.std);
  const std::vector<double> fps = {ds.fps};
  m["fps"] = formats::NpyArray::from_f8({}, fps);

  nlohmann::json meta = ds.meta.is_object() ? ds.meta : nlohmann::json::object();
  meta["format"] = kDatasetFormat;
  meta["version"] = kDatasetVersion;
  meta["checksum"] = std::to_string(dataset_checksum(m));
  const std::vector<std::string> meta_text = {meta.dump()};
  m["meta"] = formats::NpyArray::from_unicode({}, meta_text);
  const std::vector<std::string> stored = {"rot6d", "trans"};
  formats::write_npz(path, m, true, stored);
}

Dataset load_dataset(const std::filesystem::path& path, FrameStorage storage) {
  const std::string file = path.string();
  if (storage == FrameStorage::memory) return parse_dataset(formats::load_npz(path), file);
  auto m = formats::load_npz(path, kIndexMembers);  // first: it checks that the path is a readable file
  auto frames = FrameFile::open(path, file);
  if (!frames) m.merge(formats::load_npz(path, std::vector<std::string>{"rot6d", "trans"}));  // deflated: into memory
  return parse(m, file, std::move(frames));
}

Dataset parse_dataset(const formats::NpyMap& m, const std::string& file) { return parse(m, file, nullptr); }

namespace {

Dataset parse(const formats::NpyMap& m, const std::string& file, std::shared_ptr<const FrameFile> frame_file) {
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(member(m, "meta", file).scalar_string());
  } catch (const nlohmann::json::exception&) {
    throw Error("dataset " + file + ": the meta member is not valid JSON");
  }
  // Typed reads: a key of another type is a refusal, not a json::type_error.
  auto text_key = [&](const char* k) {
    return meta.is_object() && meta.contains(k) && meta[k].is_string() ? meta[k].get<std::string>() : std::string();
  };
  const std::string format = text_key("format");
  if (!meta.is_object() || format != kDatasetFormat)
    throw Error("dataset " + file + ": not a teach dataset (format '" + printable(format) + "')");
  const int64_t version =
      meta.contains("version") && meta["version"].is_number_integer() ? meta["version"].get<int64_t>() : -1;
  if (version != kDatasetVersion)
    throw Error("dataset " + file + ": version " + std::to_string(version) + " is not supported (this teach reads " +
                std::to_string(kDatasetVersion) + "); prepare it again");
  // With the frames in the file, this pass also checks that they are finite.
  if (text_key("checksum") != std::to_string(checksum(m, frame_file.get(), file)))
    throw Error("dataset " + file + ": checksum mismatch: the file is corrupted");

  const auto frame_shape = [&](FrameFile::Which w) -> const std::vector<int64_t>& {
    return frame_file ? frame_file->shape(w) : member(m, w == FrameFile::rot6d ? "rot6d" : "trans", file).shape;
  };
  const auto& rot_shape = frame_shape(FrameFile::rot6d);
  if (rot_shape.size() != 3) throw Error("dataset " + file + ": rot6d must be (frames, 22, 6)");
  const int64_t F = rot_shape[0];
  if (F < 0 || F > kMaxItems) throw Error("dataset " + file + ": absurd frame count " + std::to_string(F));
  if (rot_shape != std::vector<int64_t>{F, 22, 6}) throw Error("dataset " + file + ": rot6d must be (frames, 22, 6)");
  if (frame_shape(FrameFile::trans) != std::vector<int64_t>{F, 3})
    throw Error("dataset " + file + ": trans must be (" + std::to_string(F) + ", 3), for rot6d's frames");
  Dataset ds;
  ds.meta = meta;
  ds.fps = member(m, "fps", file).scalar_double();
  const auto names = member(m, "clip_name", file).to_strings();
  const int64_t C = int64_t(names.size());
  const auto texts = member(m, "clip_text", file).to_strings();
  const auto sources = member(m, "clip_source", file).to_strings();
  const auto starts = member(m, "clip_start", file).to_int64s();
  const auto frames = member(m, "clip_frames", file).to_int64s();
  const auto val = member(m, "clip_val", file).to_int64s();
  for (const char* k : {"clip_text", "clip_source", "clip_start", "clip_frames", "clip_val"})
    expect_shape(member(m, k, file), {C}, file);
  if (frame_file) {
    ds.frame_file = std::move(frame_file);
  } else {
    ds.rot6d = member(m, "rot6d", file).to_floats();
    ds.trans = member(m, "trans", file).to_floats();
  }
  int64_t expect_start = 0;
  for (int64_t i = 0; i < C; ++i) {
    if (starts[i] != expect_start || frames[i] < 1)
      throw Error("dataset " + file + ": clip " + std::to_string(i) + " does not follow the previous one");
    expect_start += frames[i];
    ds.clips.push_back({names[i], texts[i], sources[i], starts[i], frames[i], val[i] != 0});
  }
  if (expect_start != F)
    throw Error("dataset " + file + ": the clips cover " + std::to_string(expect_start) + " of " + std::to_string(F) +
                " frames");

  auto clip_ok = [&](int64_t c, int64_t end, const std::string& what) {
    if (c < 0 || c >= C || end > frames[c]) throw Error("dataset " + file + ": " + what + " lies outside its clip");
  };
  const auto sc = member(m, "seg_clip", file).to_int64s(), sb = member(m, "seg_begin", file).to_int64s(),
             se = member(m, "seg_end", file).to_int64s();
  const auto st = member(m, "seg_text", file).to_strings();
  const int64_t S = int64_t(sc.size());
  for (const char* k : {"seg_begin", "seg_end", "seg_text"}) expect_shape(member(m, k, file), {S}, file);
  for (int64_t i = 0; i < S; ++i) {
    if (sb[i] < 0 || se[i] < sb[i])
      throw Error("dataset " + file + ": segment " + std::to_string(i) + " has a bad range");
    clip_ok(sc[i], se[i], "segment " + std::to_string(i));
    ds.segments.push_back({int32_t(sc[i]), sb[i], se[i], st[i]});
  }
  const auto pc = member(m, "pair_clip", file).to_int64s();
  const int64_t P = int64_t(pc.size());
  for (const char* k :
       {"pair_a_begin", "pair_t_begin", "pair_b_begin", "pair_b_end", "pair_transition", "pair_text_a", "pair_text_b"})
    expect_shape(member(m, k, file), {P}, file);
  const auto pa = member(m, "pair_a_begin", file).to_int64s(), pt = member(m, "pair_t_begin", file).to_int64s(),
             pb = member(m, "pair_b_begin", file).to_int64s(), pe = member(m, "pair_b_end", file).to_int64s(),
             ptr = member(m, "pair_transition", file).to_int64s();
  const auto ta = member(m, "pair_text_a", file).to_strings(), tb = member(m, "pair_text_b", file).to_strings();
  // Written since teach 0.3 (files before: every pair a window, drawn uniformly).
  std::vector<std::string> psrc(size_t(P), std::string(to_string(PairSource::window)));
  std::vector<double> pw(size_t(P), 1.0);
  if (m.count("pair_source")) {
    expect_shape(m.at("pair_source"), {P}, file);
    psrc = m.at("pair_source").to_strings();
  }
  if (m.count("pair_weight")) {
    expect_shape(m.at("pair_weight"), {P}, file);
    pw = m.at("pair_weight").to_doubles();
  }
  double total_weight = 0;
  for (int64_t i = 0; i < P; ++i) {
    if (!(0 <= pa[i] && pa[i] < pt[i] && pt[i] <= pb[i] && pb[i] < pe[i]))
      throw Error("dataset " + file + ": pair " + std::to_string(i) + " has a bad frame range");
    clip_ok(pc[i], pe[i], "pair " + std::to_string(i));
    if (!(std::isfinite(pw[size_t(i)]) && pw[size_t(i)] >= 0))
      throw Error("dataset " + file + ": pair " + std::to_string(i) + " has a weight that is not a finite number >= 0");
    PairSource src;
    try {
      src = parse_pair_source(psrc[size_t(i)]);
    } catch (const Error& e) {
      throw Error("dataset " + file + ": pair " + std::to_string(i) + ": " + e.what());
    }
    total_weight += pw[size_t(i)];
    ds.pairs.push_back({int32_t(pc[i]), pa[i], pt[i], pb[i], pe[i], ta[i], tb[i], ptr[i] != 0, src, pw[size_t(i)]});
  }
  if (P > 0 && !(total_weight > 0)) throw Error("dataset " + file + ": every pair has weight 0");
  const auto& mean = member(m, "feat_mean", file);
  const auto& sd = member(m, "feat_std", file);
  expect_shape(mean, {135}, file);
  expect_shape(sd, {135}, file);
  ds.mean = mean.to_doubles();
  ds.std = sd.to_doubles();
  for (int i = 0; i < 135; ++i)
    if (!std::isfinite(ds.mean[i]) || !std::isfinite(ds.std[i]) || ds.std[i] < 0)
      throw Error("dataset " + file + ": statistics are not finite");
  for (float v : ds.rot6d)
    if (!std::isfinite(v)) throw Error("dataset " + file + ": rot6d holds non-finite values");
  for (float v : ds.trans)
    if (!std::isfinite(v)) throw Error("dataset " + file + ": trans holds non-finite values");
  return ds;
}

}  // namespace
}  // namespace teach::data
