// Helpers shared by the exporter tests (BVH, glTF): the DEFINITIONS §1 forward kinematics in teach's
// Z-up world, written here independently of the exporters, and Y-up conversion.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "teach/body/motion_result.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/core/mat3.h"

namespace teach::test {

inline Mat3 motion_rot(const body::MotionResult& m, int64_t t, int j) {
  Mat3 r;
  for (int k = 0; k < 9; ++k) r.m[size_t(k)] = m.rots[size_t((t * 22 + j) * 9 + k)];
  return r;
}

inline void set_motion_rot(body::MotionResult& m, int64_t t, int j, const Mat3& r) {
  for (int k = 0; k < 9; ++k) m.rots[size_t((t * 22 + j) * 9 + k)] = r.m[size_t(k)];
}

// Recomputes m.joints from m.rots and m.transl (DEFINITIONS §1: G0 = R0, p0 = trans + offset0;
// Gi = Gparent Ri, pi = pparent + Gparent offseti).
inline void recompute_joints(body::MotionResult& m) {
  for (int64_t t = 0; t < m.frames; ++t) {
    std::array<Mat3, 22> G;
    std::array<Vec3, 22> p;
    for (int j = 0; j < 22; ++j) {
      const auto& o = body::kRestOffsets[size_t(j)];
      const Vec3 off{o[0], o[1], o[2]};
      const int par = body::kParents[size_t(j)];
      const Mat3 R = motion_rot(m, t, j);
      if (par < 0) {
        const Vec3 tr{m.transl[size_t(t * 3)], m.transl[size_t(t * 3 + 1)], m.transl[size_t(t * 3 + 2)]};
        G[0] = R;
        p[0] = tr + off;
      } else {
        G[size_t(j)] = G[size_t(par)] * R;
        p[size_t(j)] = p[size_t(par)] + G[size_t(par)] * off;
      }
      for (int k = 0; k < 3; ++k) m.joints[size_t((t * 22 + j) * 3 + k)] = p[size_t(j)][size_t(k)];
    }
  }
}

// C * joints[t][j] with C = body::kZupToYup: (x, y, z) -> (x, z, -y).
inline Vec3 yup_joint(const body::MotionResult& m, int64_t t, int j) {
  const auto p = m.joint(t, j);
  return {p[0], p[2], -p[1]};
}

// `write` must throw a one-line teach::Error that names `path`'s file and contains `needle`.
inline void expect_write_error(const std::filesystem::path& path, const std::function<void()>& write,
                               const std::string& needle) {
  try {
    write();
    ADD_FAILURE() << "no error; expected " << needle;
  } catch (const teach::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_NE(msg.find(path.filename().string()), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// Number of entries in a folder (a failed write must leave nothing behind).
inline size_t entries(const std::filesystem::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace teach::test
