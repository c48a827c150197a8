#include "teach/io/result_npz.h"

#include <cmath>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/formats/npy.h"

namespace teach::io {
namespace {

// Axis-angle of a row-major rotation matrix through its quaternion (largest-component
// solution, so it stays accurate near 180 degrees); angle in [0, pi].
std::array<double, 3> matrix_to_axis_angle(const double* R) {
  const double tr = R[0] + R[4] + R[8];
  double w, x, y, z;
  if (tr > R[0] && tr > R[4] && tr > R[8]) {
    const double s = 2 * std::sqrt(std::max(0.0, 1 + tr));
    w = s / 4, x = (R[7] - R[5]) / s, y = (R[2] - R[6]) / s, z = (R[3] - R[1]) / s;
  } else if (R[0] > R[4] && R[0] > R[8]) {
    const double s = 2 * std::sqrt(std::max(0.0, 1 + R[0] - R[4] - R[8]));
    w = (R[7] - R[5]) / s, x = s / 4, y = (R[1] + R[3]) / s, z = (R[2] + R[6]) / s;
  } else if (R[4] > R[8]) {
    const double s = 2 * std::sqrt(std::max(0.0, 1 + R[4] - R[0] - R[8]));
    w = (R[2] - R[6]) / s, x = (R[1] + R[3]) / s, y = s / 4, z = (R[5] + R[7]) / s;
  } else {
    const double s = 2 * std::sqrt(std::max(0.0, 1 + R[8] - R[0] - R[4]));
    w = (R[3] - R[1]) / s, x = (R[2] + R[6]) / s, y = (R[5] + R[7]) / s, z = s / 4;
  }
  if (w < 0) w = -w, x = -x, y = -y, z = -z;
  const double n = std::sqrt(x * x + y * y + z * z);
  if (n < 1e-12) return {2 * x, 2 * y, 2 * z};
  const double angle = 2 * std::atan2(n, w);
  return {x / n * angle, y / n * angle, z / n * angle};
}

const formats::NpyArray& need(const formats::NpyMap& m, const std::string& k, const std::string& file) {
  auto it = m.find(k);
  if (it == m.end()) throw Error("result " + file + ": missing '" + k + "' (not a teach result npz?)");
  return it->second;
}

}  // namespace

std::string result_npz_bytes(const body::MotionResult& m) {
  body::validate(m);
  formats::NpyMap npz;
  const int64_t T = m.frames, K = int64_t(m.texts.size());
  npz["rots"] = formats::NpyArray::from_f8({T, 22, 3, 3}, m.rots);
  npz["transl"] = formats::NpyArray::from_f8({T, 3}, m.transl);
  npz["joints"] = formats::NpyArray::from_f8({T, 22, 3}, m.joints);
  npz["texts"] = formats::NpyArray::from_unicode({K}, m.texts);
  npz["lengths"] = formats::NpyArray::from_i8({K}, m.lengths);
  const std::vector<double> fps = {m.fps};
  npz["fps"] = formats::NpyArray::from_f8({}, fps);
  return formats::npz_bytes(npz, "result");  // stored: deflate saves ~11 % on float64 motion at ~30 MB/s
}

void save_result_npz(const std::filesystem::path& path, const body::MotionResult& m) {
  write_file_atomic(path, result_npz_bytes(m));
}

body::MotionResult load_result_npz(const std::filesystem::path& path) {
  const std::string file = path.string();
  const auto npz = formats::load_npz(path);
  body::MotionResult m;
  const auto& rots = need(npz, "rots", file);
  if (rots.shape.size() != 4 || rots.shape[1] != 22 || rots.shape[2] != 3 || rots.shape[3] != 3)
    throw Error("result " + file + ": rots must be (T, 22, 3, 3)");
  m.frames = rots.shape[0];
  m.rots = rots.to_doubles();
  m.transl = need(npz, "transl", file).to_doubles();
  m.joints = need(npz, "joints", file).to_doubles();
  m.texts = need(npz, "texts", file).to_strings();
  m.lengths = need(npz, "lengths", file).to_int64s();
  m.fps = need(npz, "fps", file).scalar_double();
  try {
    body::validate(m);
  } catch (const Error& e) {
    throw Error("result " + file + ": " + e.what());
  }
  return m;
}

std::string amass_npz_bytes(const body::MotionResult& m) {
  body::validate(m);
  const int64_t T = m.frames;
  std::vector<double> poses(size_t(T * 66));
  for (int64_t t = 0; t < T; ++t)
    for (int j = 0; j < 22; ++j) {
      const auto aa = matrix_to_axis_angle(&m.rots[size_t((t * 22 + j) * 9)]);
      for (int k = 0; k < 3; ++k) poses[size_t(t * 66 + j * 3 + k)] = aa[k];
    }
  formats::NpyMap npz;
  npz["poses"] = formats::NpyArray::from_f8({T, 66}, poses);
  npz["trans"] = formats::NpyArray::from_f8({T, 3}, m.transl);
  const std::vector<double> fps = {m.fps};
  npz["mocap_framerate"] = formats::NpyArray::from_f8({}, fps);
  const std::vector<double> betas(16, 0.0);
  npz["betas"] = formats::NpyArray::from_f8({16}, betas);
  const std::vector<std::string> gender = {"neutral"};
  npz["gender"] = formats::NpyArray::from_unicode({}, gender);
  return formats::npz_bytes(npz, "amass clip");
}

void save_amass_npz(const std::filesystem::path& path, const body::MotionResult& m) {
  write_file_atomic(path, amass_npz_bytes(m));
}

}  // namespace teach::io
