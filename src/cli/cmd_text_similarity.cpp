// teach text-similarity: cosine similarity matrix of the sentence embeddings of 2+ texts.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "teach/teach.hpp"

namespace teach::cli {

Command register_text_similarity(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "text-similarity", "Cosine similarity of texts under the frozen text encoder (Universal Sentence Encoder Lite)");
  auto texts = std::make_shared<std::vector<std::string>>();
  auto dir = std::make_shared<std::string>();
  auto show_tokens = std::make_shared<bool>(false);
  sub->add_option("TEXT", *texts, "Two or more texts")->required()->expected(2, -1);
  sub->add_option("--model-dir", *dir,
                  "Folder with model.json, its shards and vocab.json (default: the use_lite folder of teach's "
                  "data folder)");
  sub->add_flag("--tokens", *show_tokens, "Also print each text's token pieces");
  return {sub, [texts, dir, show_tokens] {
            const auto enc = SentenceEncoder::load(*dir);
            const auto e = enc.encode(*texts);
            const int64_t n = static_cast<int64_t>(texts->size()), d = enc.dim();
            for (int64_t i = 0; i < n; ++i) {
              std::cout << "[" << i << "] " << (*texts)[i] << "\n";
              if (*show_tokens) {
                std::cout << "     tokens:";
                for (const auto& [piece, id] : enc.tokens((*texts)[i])) std::cout << " " << piece << "(" << id << ")";
                std::cout << "\n";
              }
            }
            std::cout << "cosine similarity:\n     " << std::flush;
            for (int64_t j = 0; j < n; ++j) std::printf("%8s", ("[" + std::to_string(j) + "]").c_str());
            std::printf("\n");
            for (int64_t i = 0; i < n; ++i) {
              std::printf("%5s", ("[" + std::to_string(i) + "]").c_str());
              for (int64_t j = 0; j < n; ++j) std::printf("%8.4f", similarity(&e[size_t(i * d)], &e[size_t(j * d)], d));
              std::printf("\n");
            }
            std::fflush(stdout);
            return 0;
          }};
}

}  // namespace teach::cli
