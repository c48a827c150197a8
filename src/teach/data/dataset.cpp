#include "teach/data/dataset.h"

#include <cmath>

#include "teach/core/error.h"
#include "teach/data/npy.h"

namespace teach::data {
namespace {

constexpr int64_t kMaxItems = int64_t(1) << 31;

template <typename T, typename F>
std::vector<T> column(const std::vector<DatasetPair>& v, F f) {
  std::vector<T> out;
  out.reserve(v.size());
  for (const auto& p : v) out.push_back(static_cast<T>(f(p)));
  return out;
}

const NpyArray& member(const NpyMap& m, const std::string& name, const std::string& file) {
  auto it = m.find(name);
  if (it == m.end()) throw Error("dataset " + file + ": missing member '" + name + "'");
  return it->second;
}

void expect_shape(const NpyArray& a, const std::vector<int64_t>& shape, const std::string& file) {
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

uint64_t dataset_checksum(const NpyMap& m) {
  uint64_t h = fnv1a64("teach", 5);
  for (const auto& [name, a] : m) {
    if (name == "meta") continue;
    h = fnv1a64(name.data(), name.size(), h);
    const auto bytes = serialize_npy(a);
    h = fnv1a64(bytes.data(), bytes.size(), h);
  }
  return h;
}

bool split_is_val(const std::string& clip_name, int val_percent) {
  return int(fnv1a64(clip_name.data(), clip_name.size()) % 100) < val_percent;
}

void save_dataset(const std::filesystem::path& path, const Dataset& ds) {
  const int64_t C = int64_t(ds.clips.size()), F = ds.total_frames();
  if (int64_t(ds.rot6d.size()) != F * 132) throw Error("dataset: rot6d and trans disagree on the frame count");
  if (ds.mean.size() != 135 || ds.std.size() != 135) throw Error("dataset: statistics must have 135 values");
  NpyMap m;
  std::vector<std::string> names, texts, sources;
  std::vector<int64_t> starts, frames;
  std::vector<uint8_t> val;
  for (const auto& c : ds.clips) {
    names.push_back(c.name), texts.push_back(c.text), sources.push_back(c.source);
    starts.push_back(c.start), frames.push_back(c.frames), val.push_back(c.val);
  }
  m["clip_name"] = NpyArray::from_unicode({C}, names);
  m["clip_text"] = NpyArray::from_unicode({C}, texts);
  m["clip_source"] = NpyArray::from_unicode({C}, sources);
  m["clip_start"] = NpyArray::from_i8({C}, starts);
  m["clip_frames"] = NpyArray::from_i8({C}, frames);
  m["clip_val"] = NpyArray::from_u1({C}, val);
  m["rot6d"] = NpyArray::from_f4({F, 22, 6}, ds.rot6d);
  m["trans"] = NpyArray::from_f4({F, 3}, ds.trans);
  const int64_t S = int64_t(ds.segments.size());
  std::vector<int64_t> sc, sb, se;
  std::vector<std::string> st;
  for (const auto& s : ds.segments)
    sc.push_back(s.clip), sb.push_back(s.begin), se.push_back(s.end), st.push_back(s.text);
  m["seg_clip"] = NpyArray::from_i8({S}, sc);
  m["seg_begin"] = NpyArray::from_i8({S}, sb);
  m["seg_end"] = NpyArray::from_i8({S}, se);
  m["seg_text"] = NpyArray::from_unicode({S}, st);
  const int64_t P = int64_t(ds.pairs.size());
  m["pair_clip"] = NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.clip; }));
  m["pair_a_begin"] = NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.a_begin; }));
  m["pair_t_begin"] = NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.t_begin; }));
  m["pair_b_begin"] = NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.b_begin; }));
  m["pair_b_end"] = NpyArray::from_i8({P}, column<int64_t>(ds.pairs, [](auto& p) { return p.b_end; }));
  m["pair_transition"] = NpyArray::from_u1({P}, column<uint8_t>(ds.pairs, [](auto& p) { return p.from_transition; }));
  std::vector<std::string> ta, tb;
  for (const auto& p : ds.pairs) ta.push_back(p.text_a), tb.push_back(p.text_b);
  m["pair_text_a"] = NpyArray::from_unicode({P}, ta);
  m["pair_text_b"] = NpyArray::from_unicode({P}, tb);
  m["feat_mean"] = NpyArray::from_f8({135}, ds.mean);
  m["feat_std"] = NpyArray::from_f8({135}, ds.std);
  const std::vector<double> fps = {ds.fps};
  m["fps"] = NpyArray::from_f8({}, fps);

  nlohmann::json meta = ds.meta.is_object() ? ds.meta : nlohmann::json::object();
  meta["format"] = kDatasetFormat;
  meta["version"] = kDatasetVersion;
  meta["checksum"] = std::to_string(dataset_checksum(m));
  const std::vector<std::string> meta_text = {meta.dump()};
  m["meta"] = NpyArray::from_unicode({}, meta_text);
  write_npz(path, m, true);
}

Dataset load_dataset(const std::filesystem::path& path) { return parse_dataset(load_npz(path), path.string()); }

Dataset parse_dataset(const NpyMap& m, const std::string& file) {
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
  if (text_key("checksum") != std::to_string(dataset_checksum(m)))
    throw Error("dataset " + file + ": checksum mismatch: the file is corrupted");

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
  const auto& rot = member(m, "rot6d", file);
  if (rot.shape.size() != 3) throw Error("dataset " + file + ": rot6d must be (frames, 22, 6)");
  const int64_t F = rot.shape[0];
  if (F < 0 || F > kMaxItems) throw Error("dataset " + file + ": absurd frame count " + std::to_string(F));
  expect_shape(rot, {F, 22, 6}, file);
  expect_shape(member(m, "trans", file), {F, 3}, file);
  ds.rot6d = rot.to_floats();
  ds.trans = member(m, "trans", file).to_floats();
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
  for (int64_t i = 0; i < P; ++i) {
    if (!(0 <= pa[i] && pa[i] < pt[i] && pt[i] <= pb[i] && pb[i] < pe[i]))
      throw Error("dataset " + file + ": pair " + std::to_string(i) + " has a bad frame range");
    clip_ok(pc[i], pe[i], "pair " + std::to_string(i));
    ds.pairs.push_back({int32_t(pc[i]), pa[i], pt[i], pb[i], pe[i], ta[i], tb[i], ptr[i] != 0});
  }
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

}  // namespace teach::data
