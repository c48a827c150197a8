// Test helpers for the LibTorch tests (teach_train_tests only): tensors from nested JSON arrays, closeness checks.
#pragma once

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <nlohmann/json.hpp>

namespace teach::test {

inline void flatten_json(const nlohmann::json& j, std::vector<double>& out, std::vector<int64_t>& shape, size_t depth) {
  if (j.is_array()) {
    if (shape.size() <= depth) shape.push_back(static_cast<int64_t>(j.size()));
    for (const auto& e : j) flatten_json(e, out, shape, depth + 1);
  } else {
    out.push_back(j.get<double>());
  }
}

inline at::Tensor json_tensor(const nlohmann::json& j, at::ScalarType dtype = at::kDouble) {
  std::vector<double> v;
  std::vector<int64_t> shape;
  flatten_json(j, v, shape, 0);
  return torch::tensor(v, torch::kFloat64).reshape(shape).to(dtype);
}

inline double max_abs_diff(const at::Tensor& a, const at::Tensor& b) {
  return (a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max().item<double>();
}

}  // namespace teach::test

#define EXPECT_TENSOR_NEAR(a, b, tol)                                        \
  do {                                                                       \
    ASSERT_EQ((a).sizes(), (b).sizes());                                     \
    EXPECT_LE(::teach::test::max_abs_diff((a), (b)), (tol)) << #a " vs " #b; \
  } while (0)
