#include "teach/features/rfeats.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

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

constexpr double kMinSpeed = 0.1 / 30.0;  // 0.1 m/s in metres per frame: under it a direction is noise

// The released turn's angle (canonical_turn) for a root orientation.
double heading_angle(const Mat3& root) { return geometry::axis_angle_heading(root) + std::numbers::pi / 2; }

// The angle that puts a net displacement (dx, dy) over `steps` frame steps on -x, or nullopt
// under kMinSpeed.
std::optional<double> displacement_angle(double dx, double dy, int64_t steps) {
  if (steps < 1 || std::hypot(dx, dy) < kMinSpeed * double(steps)) return std::nullopt;
  return std::atan2(dy, dx) + std::numbers::pi;
}

}  // namespace

Mat3 canonical_turn(const Motion& m) {
  check_motion(m);
  return geometry::rotation_z(heading_angle(m.rots[0]));
}

double travel_angle(const Motion& m, int64_t begin, int64_t end) {
  check_motion(m);
  if (begin < 0 || end > m.frames() || begin >= end) throw Error("travel_angle: frames outside the motion");
  constexpr int64_t kWindow = 60;  // 2 s at 30 fps
  const int64_t last = begin + std::min(kWindow, end - begin) - 1;
  const auto a = displacement_angle(m.trans[size_t(last)].x - m.trans[size_t(begin)].x,
                                    m.trans[size_t(last)].y - m.trans[size_t(begin)].y, last - begin);
  return a ? *a : heading_angle(m.rots[size_t(std::max<int64_t>(begin - 1, 0) * kNumJoints)]);
}

Mat3 travel_turn(const Motion& m, int64_t first_action) {
  return geometry::rotation_z(facing_angle(m, Facing::travel, first_action));
}

double facing_angle(const Motion& m, Facing facing, int64_t first_action) {
  check_motion(m);
  return facing == Facing::travel ? travel_angle(m, 0, std::clamp<int64_t>(first_action, 1, m.frames()))
                                  : heading_angle(m.rots[0]);
}

void turn_features(std::span<double> f, double angle) {
  if (f.size() % kFeatureDim) throw Error("features: expected frames x 135 numbers, got " + std::to_string(f.size()));
  const double c = std::cos(angle), s = std::sin(angle);
  // (x, y) -> R2^T (x, y) for the velocity; rows r0, r1 of the root -> rows of Rz(angle)^T [r0; r1].
  auto turn = [&](double& a, double& b) {
    const double x = a, y = b;
    a = c * x + s * y, b = -s * x + c * y;
  };
  for (size_t t = 0; t < f.size(); t += kFeatureDim) {
    double* row = &f[t];
    turn(row[1], row[2]);
    for (int k = 0; k < 3; ++k) turn(row[3 + k], row[6 + k]);
  }
}

double next_action_angle(std::span<const double> f) {
  if (f.empty() || f.size() % kFeatureDim)
    throw Error("features: expected frames x 135 numbers, got " + std::to_string(f.size()));
  constexpr int64_t kWindow = 15;  // the last 0.5 s: the direction the action ends in
  const int64_t T = int64_t(f.size() / kFeatureDim), n = std::min(kWindow, T);
  double dx = 0, dy = 0;
  for (int64_t t = T - n + 1; t < T; ++t) dx += f[size_t(t * kFeatureDim + 1)], dy += f[size_t(t * kFeatureDim + 2)];
  if (const auto a = displacement_angle(dx, dy, n - 1)) return *a;
  return heading_angle(geometry::rot6d_to_matrix(&f[size_t((T - 1) * kFeatureDim + 3)]));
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
  return motion_to_features(canonicalize(m, geometry::rotation_z(facing_angle(m, facing, first_action))), false);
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

void append_features_to_motion(std::span<const double> f, Motion& m, RootIntegral& r) {
  if (f.empty() || f.size() % kFeatureDim)
    throw Error("features: expected frames x 135 numbers, got " + std::to_string(f.size()));
  const int64_t T = int64_t(f.size() / kFeatureDim), T0 = m.frames();
  m.rots.resize(size_t((T0 + T) * kNumJoints));
  m.trans.resize(static_cast<size_t>(T0 + T));
  for (int64_t t = 0; t < T; ++t) {
    const double* row = &f[size_t(t * kFeatureDim)];
    r.x += row[1], r.y += row[2];  // cumsum of the velocities
    if (!r.started) r.x0 = r.x, r.y0 = r.y, r.started = true;
    m.trans[T0 + t] = {r.x - r.x0, r.y - r.y0, row[0]};
    for (int j = 0; j < kNumJoints; ++j) m.rots[(T0 + t) * kNumJoints + j] = geometry::rot6d_to_matrix(row + 3 + j * 6);
  }
}

Motion features_to_motion(std::span<const double> f) {
  Motion m;
  RootIntegral r;
  append_features_to_motion(f, m, r);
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
