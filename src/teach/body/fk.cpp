#include "teach/body/fk.h"

#include <torch/torch.h>

#include "teach/body/skeleton.h"
#include "teach/core/error.h"

namespace teach::body {

at::Tensor rest_offsets(at::ScalarType dtype) {
  auto t = torch::empty({kNumJoints, 3}, torch::kFloat64);
  auto a = t.accessor<double, 2>();
  for (int j = 0; j < kNumJoints; ++j)
    for (int k = 0; k < 3; ++k) a[j][k] = kRestOffsets[j][k];
  return t.to(dtype);
}

FkResult forward_kinematics_full(const at::Tensor& rots, const at::Tensor& trans,
                                 const at::Tensor& offsets_in) {
  if (rots.dim() < 3 || rots.size(-3) != kNumJoints || rots.size(-2) != 3 || rots.size(-1) != 3)
    throw Error("forward_kinematics: rots must be (..., 22, 3, 3), got " + c10::str(rots.sizes()));
  if (trans.dim() < 1 || trans.size(-1) != 3 || trans.sizes().slice(0, trans.dim() - 1) !=
                                                    rots.sizes().slice(0, rots.dim() - 3))
    throw Error("forward_kinematics: trans must be (..., 3) matching rots, got " +
                c10::str(trans.sizes()) + " for rots " + c10::str(rots.sizes()));
  auto offsets = offsets_in.defined() ? offsets_in.to(rots.dtype()) : rest_offsets(rots.scalar_type());
  if (offsets.sizes() != at::IntArrayRef({kNumJoints, 3}))
    throw Error("forward_kinematics: offsets must be (22, 3), got " + c10::str(offsets.sizes()));

  std::vector<at::Tensor> G(kNumJoints), p(kNumJoints);
  G[0] = rots.select(-3, 0);
  p[0] = trans + offsets[0];
  for (int i = 1; i < kNumJoints; ++i) {
    const int par = kParents[i];
    G[i] = torch::matmul(G[par], rots.select(-3, i));
    p[i] = p[par] + torch::matmul(G[par], offsets[i].unsqueeze(-1)).squeeze(-1);
  }
  return {torch::stack(p, -2), torch::stack(G, -3)};
}

at::Tensor forward_kinematics(const at::Tensor& rots, const at::Tensor& trans, const at::Tensor& offsets) {
  return forward_kinematics_full(rots, trans, offsets).joints;
}

}  // namespace teach::body
