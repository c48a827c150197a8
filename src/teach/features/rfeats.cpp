#include "teach/features/rfeats.h"

#include <torch/torch.h>

#include <numbers>

#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/geometry/rotation.h"

namespace teach::features {
namespace {

void check_motion(const Motion& m) {
  const auto& r = m.rots;
  if (!r.defined() || r.dim() < 4 || r.size(-3) != body::kNumJoints || r.size(-2) != 3 || r.size(-1) != 3)
    throw Error("motion: rots must be (..., T, 22, 3, 3), got " + (r.defined() ? c10::str(r.sizes()) : "none"));
  if (!m.trans.defined() || m.trans.dim() != r.dim() - 2 || m.trans.size(-1) != 3 ||
      m.trans.sizes().slice(0, m.trans.dim() - 1) != r.sizes().slice(0, r.dim() - 3))
    throw Error("motion: trans must be (..., T, 3) matching rots, got " +
                (m.trans.defined() ? c10::str(m.trans.sizes()) : "none"));
  if (r.size(-4) < 1) throw Error("motion: no frames");
}

// Rotates (..., T, 2) row vectors v by R2^T (v R2), with R (..., 3, 3) constant over T.
at::Tensor turn_xy(const at::Tensor& R, const at::Tensor& xy) {
  return torch::matmul(xy, R.narrow(-2, 0, 2).narrow(-1, 0, 2));
}

}  // namespace

at::Tensor trajectory_velocity(const at::Tensor& xy) {
  auto d = xy.diff(1, -2);
  return torch::cat({torch::zeros_like(xy.narrow(-2, 0, 1)), d}, -2);
}

at::Tensor canonical_turn(const Motion& m) {
  check_motion(m);
  auto G0 = m.rots.select(-3, 0).select(-3, 0);  // (..., 3, 3): root of frame 0
  return geometry::rotation_z(geometry::axis_angle_heading(G0) + std::numbers::pi / 2);
}

Motion canonicalize(const Motion& m) {
  auto R = canonical_turn(m);
  auto Rt = R.transpose(-1, -2).unsqueeze(-3);  // over T
  auto G0 = torch::matmul(Rt, m.rots.select(-3, 0));
  auto rots = torch::cat({G0.unsqueeze(-3), m.rots.narrow(-3, 1, body::kNumJoints - 1)}, -3);
  auto xy = m.trans.narrow(-1, 0, 2);
  auto traj = turn_xy(R, xy - xy.narrow(-2, 0, 1));
  return {rots, torch::cat({traj, m.trans.narrow(-1, 2, 1)}, -1)};
}

at::Tensor motion_to_features(const Motion& m_in, bool canon) {
  check_motion(m_in);
  const Motion m = canon ? canonicalize(m_in) : m_in;
  auto height = m.trans.narrow(-1, 2, 1);
  auto vel = trajectory_velocity(m.trans.narrow(-1, 0, 2));
  auto rot6d = geometry::matrix_to_rot6d(m.rots).flatten(-2);  // (..., T, 132)
  return torch::cat({height, vel, rot6d}, -1);
}

Motion features_to_motion(const at::Tensor& f) {
  if (!f.defined() || f.dim() < 2 || f.size(-1) != kFeatureDim)
    throw Error("features: expected (..., T, 135), got " + (f.defined() ? c10::str(f.sizes()) : "none"));
  auto height = f.narrow(-1, 0, 1);
  auto traj = f.narrow(-1, 1, 2).cumsum(-2);
  traj = traj - traj.narrow(-2, 0, 1);
  auto sizes = f.sizes().vec();
  sizes.back() = body::kNumJoints;
  sizes.push_back(6);
  auto rots = geometry::rot6d_to_matrix(f.narrow(-1, 3, 132).reshape(sizes));
  return {rots, torch::cat({traj, height}, -1)};
}

const std::vector<std::string>& feature_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"root_height(transl_z)", "vel_x(transl,canonical)", "vel_y(transl,canonical)"};
    for (int j = 0; j < body::kNumJoints; ++j) {
      std::string joint(body::kJointNames[j]);
      if (j == 0) joint += "(global_orient)";
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c)
          n.push_back(joint + ".R[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
    return n;
  }();
  return names;
}

}  // namespace teach::features
