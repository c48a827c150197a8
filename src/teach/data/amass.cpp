#include "teach/data/amass.h"

#include <algorithm>
#include <cmath>
#include <string_view>

#include "teach/core/error.h"
#include "teach/formats/npy.h"

namespace teach::data {
namespace {

const formats::NpyArray& require(const formats::NpyMap& m, const std::string& key, const std::string& file) {
  auto it = m.find(key);
  if (it == m.end()) throw Error(file + ": missing key '" + key + "'");
  return it->second;
}

std::vector<double> finite_values(const formats::NpyArray& a) {
  std::vector<double> v = a.to_doubles();
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) throw Error(a.name + ": non-finite value at element " + std::to_string(i));
  return v;
}

std::string shape_text(const std::vector<int64_t>& shape) {
  std::string s;
  for (int64_t d : shape) s += (s.empty() ? "" : " x ") + std::to_string(d);
  return s.empty() ? "scalar" : s;
}

}  // namespace

AmassClip load_amass(const std::filesystem::path& path) {
  const std::string file = path.string();
  static const std::vector<std::string> kKeys = {"poses", "trans", "mocap_framerate", "mocap_frame_rate",
                                                 "betas", "gender"};
  const formats::NpyMap m = formats::load_npz(path, kKeys);
  AmassClip c;

  const formats::NpyArray& poses = require(m, "poses", file);
  if (poses.shape.size() != 2 || poses.shape[0] < 1 || poses.shape[1] < kBodyPoseDim || poses.shape[1] % 3 != 0)
    throw Error(poses.name + ": expected frames x D poses with D >= 66 and a multiple of 3, got " +
                shape_text(poses.shape));
  c.frames = poses.shape[0];
  c.pose_dim = int(poses.shape[1]);
  c.poses = finite_values(poses);

  const formats::NpyArray& trans = require(m, "trans", file);
  if (trans.shape != std::vector<int64_t>{c.frames, 3})
    throw Error(trans.name + ": expected " + std::to_string(c.frames) + " x 3 (one row per pose), got " +
                shape_text(trans.shape));
  c.trans = finite_values(trans);

  // Both spellings occur in AMASS releases (SMPL-H vs SMPL-X files).
  const bool old_key = m.count("mocap_framerate") != 0;
  if (!old_key && !m.count("mocap_frame_rate"))
    throw Error(file + ": missing key 'mocap_framerate' (or 'mocap_frame_rate')");
  const formats::NpyArray& rate = m.at(old_key ? "mocap_framerate" : "mocap_frame_rate");
  const std::vector<double> rate_values = finite_values(rate);
  if (rate_values.size() != 1) throw Error(rate.name + ": expected a single number, got " + shape_text(rate.shape));
  c.fps = rate_values[0];
  if (!(c.fps > 0)) throw Error(rate.name + ": frame rate must be positive, got " + std::to_string(c.fps));
  // Frame rates the released preprocessing corrects for mislabelled AMASS subsets.
  if (file.find("BMLhandball") != std::string::npos) c.fps = 240;
  if (file.find("20160930_50032") != std::string::npos || file.find("20161014_50033") != std::string::npos) c.fps = 59;

  const formats::NpyArray& betas = require(m, "betas", file);
  if (betas.shape.size() != 1) throw Error(betas.name + ": expected a 1-D array, got " + shape_text(betas.shape));
  c.betas = finite_values(betas);

  c.gender = require(m, "gender", file).scalar_string();
  return c;
}

std::vector<int64_t> resample_indices(int64_t n_frames, double fps, double target_fps) {
  if (!std::isfinite(fps) || fps <= 0 || !std::isfinite(target_fps) || target_fps <= 0)
    throw Error("resample_indices: frame rates must be finite and positive (fps " + std::to_string(fps) + ", target " +
                std::to_string(target_fps) + ")");
  if (n_frames < 0) throw Error("resample_indices: negative frame count " + std::to_string(n_frames));
  if (double(n_frames) < kMinClipSeconds * fps)
    throw Error("resample_indices: clip too short: " + std::to_string(n_frames) + " frames at " + std::to_string(fps) +
                " fps is under 0.5 s");
  if (target_fps > fps)
    throw Error("resample_indices: cannot upsample from " + std::to_string(fps) + " to " + std::to_string(target_fps) +
                " fps");
  // Same floating-point steps as numpy.linspace(0, n-1, num, dtype=int): i * step, then
  // truncation; the last index is exactly n-1.
  const int64_t num = int64_t(target_fps / fps * double(n_frames));
  std::vector<int64_t> idx(std::size_t(std::max<int64_t>(num, 0)));
  if (num == 0) return idx;
  const double step = num > 1 ? double(n_frames - 1) / double(num - 1) : 0.0;
  for (int64_t i = 0; i < num; ++i) idx[i] = int64_t(double(i) * step);
  if (num > 1) idx.back() = n_frames - 1;
  return idx;
}

SequenceLengthFn amass_sequence_length(const std::filesystem::path& root) {
  return [root](const BabelSequence& seq) -> std::optional<int64_t> {
    const std::filesystem::path rel(seq.feat_p);
    if (rel.is_absolute())
      throw Error("BABEL sequence " + seq.sid + ": feat_p '" + seq.feat_p + "' must be relative to the AMASS root");
    std::filesystem::path file = root / rel;
    // exists, not is_regular_file: a FIFO or a device there is an error (load_amass), not a gap.
    if (!std::filesystem::exists(file)) {
      auto it = rel.begin();
      if (it == rel.end() || ++it == rel.end()) return std::nullopt;
      std::filesystem::path rest;
      for (; it != rel.end(); ++it) rest /= *it;
      file = root / rest;
      if (!std::filesystem::exists(file)) return std::nullopt;
    }
    const AmassClip clip = load_amass(file);
    try {
      return static_cast<int64_t>(resample_indices(clip.frames, clip.fps).size());
    } catch (const Error& e) {
      throw Error(file.string() + " (BABEL sequence " + seq.sid + "): " + e.what());
    }
  };
}

void write_amass_fixture(const std::filesystem::path& path, const AmassClip& clip) {
  const std::string file = path.string();
  constexpr int kSmplhDim = 156, kBetas = 16, kDmpls = 8, kGenderWidth = 7;
  const int64_t t = clip.frames;
  if (t < 1 || clip.pose_dim < kBodyPoseDim || clip.pose_dim > kSmplhDim ||
      clip.poses.size() != std::size_t(t * clip.pose_dim) || clip.trans.size() != std::size_t(t * 3))
    throw Error(file + ": inconsistent clip (frames " + std::to_string(t) + ", pose_dim " +
                std::to_string(clip.pose_dim) + ", " + std::to_string(clip.poses.size()) + " pose and " +
                std::to_string(clip.trans.size()) + " trans values)");
  if (clip.betas.size() > kBetas) throw Error(file + ": more than 16 betas");
  if (clip.gender.size() > kGenderWidth) throw Error(file + ": gender '" + clip.gender + "' is over 7 characters");

  std::vector<double> poses(std::size_t(t * kSmplhDim), 0.0);
  for (int64_t f = 0; f < t; ++f)
    std::copy_n(clip.poses.begin() + f * clip.pose_dim, clip.pose_dim, poses.begin() + f * kSmplhDim);
  std::vector<double> betas(kBetas, 0.0);
  std::copy(clip.betas.begin(), clip.betas.end(), betas.begin());
  const std::vector<double> dmpls(std::size_t(t * kDmpls), 0.0);
  const double fps[] = {clip.fps};
  const std::string gender[] = {clip.gender};

  formats::NpyMap m;
  m["poses"] = formats::NpyArray::from_f8({t, kSmplhDim}, poses);
  m["trans"] = formats::NpyArray::from_f8({t, 3}, clip.trans);
  m["dmpls"] = formats::NpyArray::from_f8({t, kDmpls}, dmpls);
  m["mocap_framerate"] = formats::NpyArray::from_f8({}, fps);
  m["betas"] = formats::NpyArray::from_f8({kBetas}, betas);
  m["gender"] = formats::NpyArray::from_unicode({}, gender, kGenderWidth);
  formats::write_npz(path, m, /*compress=*/false);
}

}  // namespace teach::data
