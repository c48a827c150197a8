#include "teach/io/bvh_export.h"

#include <cmath>
#include <string>

#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/io/smpl_rig.h"

namespace teach::io {

std::array<double, 3> euler_zxy(const Mat3& r) {
  // Rz(a) Rx(b) Ry(c) = [[ca cc - sa sb sc, -sa cb, ca sc + sa sb cc],
  //                      [sa cc + ca sb sc,  ca cb, sa sc - ca sb cc],
  //                      [-cb sc,            sb,    cb cc]]
  const double cb = std::hypot(r(0, 1), r(1, 1));
  const double b = std::atan2(r(2, 1), cb);
  if (cb > 1e-12) return {std::atan2(-r(0, 1), r(1, 1)), b, std::atan2(-r(2, 0), r(2, 2))};
  // Gimbal lock (sb = +-1): only a + c (sb = 1) or a - c (sb = -1) is defined; with c = 0 the
  // first column is (cos a, sin a, 0).
  return {std::atan2(r(1, 0), r(0, 0)), b, 0.0};
}

namespace {

// `v` plus the multiple of 360 that brings it closest to `prev` (the same rotation angle).
double unwrap_degrees(double v, double prev) { return v - 360.0 * std::round((v - prev) / 360.0); }

}  // namespace

formats::Bvh smpl_bvh(const body::MotionResult& m, double unit_scale) {
  body::validate(m);
  if (!(unit_scale > 0 && std::isfinite(unit_scale))) throw Error("bvh: unit scale must be positive and finite");
  using formats::BvhChannel;
  formats::Bvh bvh;
  const std::vector<int> order = rig::depth_first_order();
  std::array<int, body::kNumJoints> file_index{};
  for (size_t i = 0; i < order.size(); ++i) file_index[size_t(order[i])] = int(i);
  for (int j : order) {
    formats::BvhJoint bj;
    bj.name = std::string(body::kJointNames[size_t(j)]);
    const int par = body::kParents[size_t(j)];
    bj.parent = par < 0 ? -1 : file_index[size_t(par)];
    // The root's rest position rides in its position channels (the posed pelvis is not
    // trans + a rotated offset), so its OFFSET is 0.
    bj.offset = par < 0 ? Vec3{} : unit_scale * rig::rest_offset(j);
    if (par < 0)
      bj.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition,
                     BvhChannel::Zrotation, BvhChannel::Xrotation, BvhChannel::Yrotation};
    else
      bj.channels = {BvhChannel::Zrotation, BvhChannel::Xrotation, BvhChannel::Yrotation};
    if (const auto e = rig::end_site(j)) bj.end_site = unit_scale * *e;
    bvh.joints.push_back(std::move(bj));
  }
  bvh.frame_time = 1.0 / m.fps;
  bvh.frames = m.frames;
  const int nc = bvh.num_channels();
  bvh.motion.resize(size_t(m.frames) * size_t(nc));
  for (int64_t t = 0; t < m.frames; ++t) {
    double* row = &bvh.motion[size_t(t) * size_t(nc)];
    const double* prev = t > 0 ? row - nc : nullptr;
    double* v = row;
    for (int j : order) {
      if (j == 0) {
        const Vec3 p = unit_scale * rig::yup_root_position(m, t);
        for (int k = 0; k < 3; ++k) *v++ = p[size_t(k)];
      }
      const auto e = euler_zxy(rig::yup_rotation(m, t, j));
      for (int k = 0; k < 3; ++k) {
        const double deg = e[size_t(k)] * (180.0 / kPi);
        *v = prev ? unwrap_degrees(deg, prev[v - row]) : deg;
        ++v;
      }
    }
  }
  return bvh;
}

void write_smpl_bvh(const std::filesystem::path& path, const body::MotionResult& m, double unit_scale) {
  formats::Bvh bvh;
  try {
    bvh = smpl_bvh(m, unit_scale);
  } catch (const Error& e) {
    throw Error(path.string() + ": cannot write: " + e.what());
  }
  formats::write_bvh(path, bvh);
}

}  // namespace teach::io
