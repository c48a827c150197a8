#include "teach/features/rfeats.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "teach/core/error.h"
#include "teach/geometry/rotation.h"

namespace teach::features {
namespace {

using body::kNumJoints;

void check_motion(const Motion& m) {
  if (m.rots.size() != m.trans.size() * kNumJoints)
    throw Error("motion: " + std::to_string(m.rots.size()) + " rotations for " + std::to_string(m.trans.size()) +
                " frames (expected 22 per frame)");
  if (m.trans.empty()) throw Error("motion: no frames");
}

// The row vector (x, y) times the top-left 2x2 of R: R2^T (x, y).
void turn_xy(const Mat3& R, double x, double y, double& ox, double& oy) {
  ox = x * R(0, 0) + y * R(1, 0);
  oy = x * R(0, 1) + y * R(1, 1);
}

}  // namespace

Mat3 canonical_turn(const Motion& m) {
  check_motion(m);
  return geometry::rotation_z(geometry::axis_angle_heading(m.rots[0]) + std::numbers::pi / 2);
}

Mat3 travel_turn(const Motion& m, int64_t first_action) {
  check_motion(m);
  constexpr int64_t kWindow = 60;           // 2 s at 30 fps
  constexpr double kMinSpeed = 0.1 / 30.0;  // 0.1 m/s in metres per frame
  const int64_t n = std::clamp<int64_t>(first_action, 1, std::min<int64_t>(kWindow, m.frames()));
  const double dx = m.trans[size_t(n - 1)].x - m.trans[0].x, dy = m.trans[size_t(n - 1)].y - m.trans[0].y;
  if (n < 2 || std::hypot(dx, dy) < kMinSpeed * double(n - 1)) return canonical_turn(m);
  return geometry::rotation_z(std::atan2(dy, dx) + std::numbers::pi);
}

Motion canonicalize(const Motion& m) { return canonicalize(m, canonical_turn(m)); }

Motion canonicalize(const Motion& m, const Mat3& R) {
  check_motion(m);
  const Mat3 Rt = R.transpose();
  Motion out = m;
  const Vec3 origin = m.trans[0];
  for (int64_t t = 0; t < m.frames(); ++t) {
    out.rots[t * kNumJoints] = Rt * m.rots[t * kNumJoints];
    turn_xy(R, m.trans[t].x - origin.x, m.trans[t].y - origin.y, out.trans[t].x, out.trans[t].y);
  }
  return out;
}

std::vector<double> motion_to_features(const Motion& m, Facing facing, int64_t first_action) {
  check_motion(m);
  return motion_to_features(
      canonicalize(m, facing == Facing::travel ? travel_turn(m, first_action) : canonical_turn(m)), false);
}

std::vector<double> motion_to_features(const Motion& m_in, bool canon) {
  check_motion(m_in);
  const Motion m = canon ? canonicalize(m_in) : m_in;
  const int64_t T = m.frames();
  std::vector<double> f(size_t(T * kFeatureDim));
  for (int64_t t = 0; t < T; ++t) {
    double* row = &f[size_t(t * kFeatureDim)];
    row[0] = m.trans[t].z;
    row[1] = t ? m.trans[t].x - m.trans[t - 1].x : 0.0;
    row[2] = t ? m.trans[t].y - m.trans[t - 1].y : 0.0;
    for (int j = 0; j < kNumJoints; ++j)
      for (int k = 0; k < 6; ++k) row[3 + j * 6 + k] = m.rots[t * kNumJoints + j].m[k];
  }
  return f;
}

Motion features_to_motion(std::span<const double> f) {
  if (f.empty() || f.size() % kFeatureDim)
    throw Error("features: expected frames x 135 numbers, got " + std::to_string(f.size()));
  const int64_t T = int64_t(f.size() / kFeatureDim);
  Motion m;
  m.rots.resize(size_t(T * kNumJoints));
  m.trans.resize(static_cast<size_t>(T));
  double x = 0, y = 0, x0 = 0, y0 = 0;
  for (int64_t t = 0; t < T; ++t) {
    const double* row = &f[size_t(t * kFeatureDim)];
    x += row[1], y += row[2];  // cumsum of the velocities
    if (t == 0) x0 = x, y0 = y;
    m.trans[t] = {x - x0, y - y0, row[0]};
    for (int j = 0; j < kNumJoints; ++j) m.rots[t * kNumJoints + j] = geometry::rot6d_to_matrix(row + 3 + j * 6);
  }
  return m;
}

const std::vector<std::string>& feature_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"root_height(transl_z)", "vel_x(transl,canonical)", "vel_y(transl,canonical)"};
    for (int j = 0; j < kNumJoints; ++j) {
      std::string joint(body::kJointNames[j]);
      if (j == 0) joint += "(global_orient)";
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) n.push_back(joint + ".R[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
    return n;
  }();
  return names;
}

}  // namespace teach::features
