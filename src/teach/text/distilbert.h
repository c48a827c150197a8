// DistilBERT (the text encoder of the authors' released TEACH: distilbert-base-uncased, frozen)
// on the inference kernels (teach/infer), from a local folder in the model hub's layout:
// config.json, vocab.txt and model.safetensors (or pytorch_model.bin, a torch.save zip read by
// formats/torch_archive.h). The architecture (transformers' DistilBertModel):
//   x = LayerNorm(word_embeddings[id] + position_embeddings[t]), eps 1e-12;
//   n_layers post-norm layers: x = sa_layer_norm(x + out_lin(attention(q_lin, k_lin, v_lin)(x)))
//   with n_heads heads (q scaled by 1/sqrt(dim / n_heads)), then
//   x = output_layer_norm(x + lin2(gelu(lin1(x)))) (erf GELU).
// TEACH uses the last hidden states of every token, [CLS] and [SEP] included, and the mask of
// the real tokens (one text at a time here, so every position is real). The sentence embedding
// (what `teach explain` compares) is the mean of the hidden states.
// Weight names may carry the "distilbert." prefix of DistilBertForMaskedLM checkpoints (its
// vocab_* head is not used).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "teach/formats/safetensors.h"
#include "teach/text/text_encoder.h"
#include "teach/text/wordpiece.h"

namespace teach::text {

struct DistilBertConfig {
  int64_t vocab_size = 30522, dim = 768, n_layers = 6, n_heads = 12, hidden_dim = 3072, max_positions = 512;
};

class DistilBertEncoder final : public TextEncoder {
 public:
  explicit DistilBertEncoder(const std::filesystem::path& dir);
  ~DistilBertEncoder() override;
  DistilBertEncoder(const DistilBertEncoder&) = delete;
  DistilBertEncoder& operator=(const DistilBertEncoder&) = delete;

  // Whether `dir` holds a DistilBERT (its config.json), as opposed to USE-Lite's files.
  static bool is_distilbert_dir(const std::filesystem::path& dir);

  formats::TextEncoderId id() const override;
  int64_t dim() const override;
  int64_t sentence_dim() const override { return dim(); }
  std::shared_ptr<const TextFeatures> encode(const std::string& text, int threads = 1) override;
  // The same from token ids ([CLS] ... [SEP]; at most max_positions).
  std::shared_ptr<const TextFeatures> encode_ids(const std::vector<int32_t>& ids, int threads = 1) const;

  const WordPieceTokenizer& tokenizer() const;
  const DistilBertConfig& config() const;
  // The weights under DistilBertModel's names (no "distilbert." prefix), float32.
  const float* weight(const std::string& name, const std::vector<int64_t>& shape) const;
  // Every parameter name with its shape, as the loader checked them.
  std::vector<std::pair<std::string, std::vector<int64_t>>> parameters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teach::text
