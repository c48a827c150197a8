// Builds inference layers from a model file's tensors under torch.nn's parameter names, packing
// every [out, in] weight into one huge-page arena (one allocation, few page faults).
#pragma once

#include <string>
#include <vector>

#include "teach/formats/safetensors.h"
#include "teach/infer/buffer.h"
#include "teach/infer/transformer.h"

namespace teach::infer {

class WeightPacker {
 public:
  explicit WeightPacker(const formats::SafeTensors& st) : st_(st) {}

  // prefix.weight [out, in], prefix.bias [out] into *dst once pack() runs. `dst` must stay put.
  void linear(const std::string& prefix, int64_t out, int64_t in, Linear* dst);
  // Rows [row0, row0 + out) of a [rows, in] weight and its bias (a slice of a packed in_proj).
  void linear_rows(const std::string& weight, const std::string& bias, int64_t rows, int64_t row0, int64_t out,
                   int64_t in, Linear* dst);
  // Separate projections prefix_i.weight [out_each, in] stacked into one [n * out_each, in]
  // layer (DistilBERT's q_lin, k_lin, v_lin as one packed q | k | v projection).
  void linear_stacked(const std::vector<std::string>& prefixes, int64_t out_each, int64_t in, Linear* dst);
  LayerNorm norm(const std::string& prefix, int64_t dim, float eps = 1e-5f);
  // torch.nn.TransformerEncoderLayer / DecoderLayer parameters under `prefix` (ending in '.').
  void encoder_layer(const std::string& prefix, int64_t d, int64_t ff, int64_t heads, EncoderLayer* dst);
  void decoder_layer(const std::string& prefix, int64_t d, int64_t ff, int64_t heads, DecoderLayer* dst);
  const float* f32(const std::string& name, const std::vector<int64_t>& shape) { return st_.f32(name, shape); }

  // Packs everything requested into one arena and fills the layers in.
  FloatBuffer pack();

 private:
  struct Request {
    std::vector<std::pair<const float*, const float*>> parts;  // weight and bias of each block of rows
    int64_t out, in;
    Linear* dst;
  };
  const formats::SafeTensors& st_;
  std::vector<Request> requests_;
};

}  // namespace teach::infer
