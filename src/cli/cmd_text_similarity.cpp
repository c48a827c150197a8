// teach text-similarity: cosine similarity matrix of the sentence embeddings of 2+ texts.
#include <cstdio>
#include <iostream>

#include <torch/torch.h>

#include "cli/commands.h"
#include "teach/text/use_lite.h"

namespace teach::cli {

Command register_text_similarity(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "text-similarity", "Cosine similarity of texts under the frozen text encoder (Universal Sentence Encoder Lite)");
  auto texts = std::make_shared<std::vector<std::string>>();
  auto dir = std::make_shared<std::string>();
  auto show_tokens = std::make_shared<bool>(false);
  sub->add_option("TEXT", *texts, "Two or more texts")->required()->expected(2, -1);
  sub->add_option("--model-dir", *dir,
                  "Folder with model.json, its shards and vocab.json (default: $TEACH_USE_DIR, else the npm "
                  "cache of scripts/setup.sh)");
  sub->add_flag("--tokens", *show_tokens, "Also print each text's token pieces");
  return {sub, [texts, dir, show_tokens] {
            text::UseLiteEncoder enc(*dir);
            at::Tensor e = enc.embed(*texts);
            e = e / e.norm(2, -1, true).clamp_min(1e-12);
            at::Tensor sim = torch::matmul(e, e.t());
            const int64_t n = static_cast<int64_t>(texts->size());
            for (int64_t i = 0; i < n; ++i) {
              std::cout << "[" << i << "] " << (*texts)[i] << "\n";
              if (*show_tokens) {
                std::cout << "     tokens:";
                for (int32_t id : enc.tokenizer().encode((*texts)[i]))
                  std::cout << " " << enc.tokenizer().piece(id) << "(" << id << ")";
                std::cout << "\n";
              }
            }
            std::cout << "cosine similarity:\n     ";
            for (int64_t j = 0; j < n; ++j) std::printf("%8s", ("[" + std::to_string(j) + "]").c_str());
            std::cout << std::flush;
            std::printf("\n");
            auto a = sim.accessor<float, 2>();
            for (int64_t i = 0; i < n; ++i) {
              std::printf("%5s", ("[" + std::to_string(i) + "]").c_str());
              for (int64_t j = 0; j < n; ++j) std::printf("%8.4f", a[i][j]);
              std::printf("\n");
            }
            std::fflush(stdout);
            return 0;
          }};
}

}  // namespace teach::cli
