// Test helpers for numeric arrays: flat values and shape from nested JSON (the Python
// references print those), and closeness checks with the worst index in the message.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/core/mat3.h"

namespace teach::test {

struct Array {
  std::vector<double> v;
  std::vector<int64_t> shape;
  size_t size() const { return v.size(); }
  double operator[](size_t i) const { return v[i]; }
};

inline void flatten_json(const nlohmann::json& j, Array& out, size_t depth) {
  if (j.is_array()) {
    if (out.shape.size() <= depth) out.shape.push_back(static_cast<int64_t>(j.size()));
    for (const auto& e : j) flatten_json(e, out, depth + 1);
  } else {
    out.v.push_back(j.get<double>());
  }
}

inline Array json_array(const nlohmann::json& j) {
  Array a;
  flatten_json(j, a, 0);
  return a;
}

// Largest |a[i] - b[i]| (infinity when the sizes differ).
template <class A, class B>
double max_abs_diff(const A& a, const B& b) {
  if (a.size() != b.size()) return INFINITY;
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(double(a[i]) - double(b[i])));
  return m;
}

// 3x3 matrices and vectors as flat doubles.
inline std::vector<double> flat(const std::vector<Mat3>& ms) {
  std::vector<double> v;
  for (const auto& m : ms) v.insert(v.end(), m.m.begin(), m.m.end());
  return v;
}
inline std::vector<double> flat(const std::vector<Vec3>& vs) {
  std::vector<double> v;
  for (const auto& p : vs) v.insert(v.end(), {p.x, p.y, p.z});
  return v;
}
inline Mat3 mat3_at(const Array& a, size_t i) {
  Mat3 m;
  for (int k = 0; k < 9; ++k) m.m[size_t(k)] = a.v[i * 9 + size_t(k)];
  return m;
}
inline Vec3 vec3_at(const Array& a, size_t i) { return {a.v[i * 3], a.v[i * 3 + 1], a.v[i * 3 + 2]}; }

}  // namespace teach::test

#define EXPECT_ALL_NEAR(a, b, tol)                                           \
  do {                                                                       \
    ASSERT_EQ((a).size(), (b).size()) << #a " vs " #b;                       \
    EXPECT_LE(::teach::test::max_abs_diff((a), (b)), (tol)) << #a " vs " #b; \
  } while (0)
