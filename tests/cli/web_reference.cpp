// The native side of ctest web.node: for the prompt sequences of a JSON file ({"sequences":
// [{"actions": [{"text", "seconds"}], "seed"}]}) and the sentences of another (a JSON array) prints
// {"motions": [{"frames", "joints": [...]}], "tokens": [[ids]]} from the native core (the
// shipped model, USE-Lite with ICU's NFKC): what teach.wasm must reproduce.
// Usage: web_reference SEQUENCES.json SENTENCES.json
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "teach/api/teach.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: web_reference SEQUENCES.json SENTENCES.json\n");
    return 2;
  }
  try {
    std::ifstream f(argv[1]), g(argv[2]);
    const auto in = nlohmann::json::parse(f), sentences = nlohmann::json::parse(g);
    const auto model = teach::Model::load();
    nlohmann::json motions = nlohmann::json::array();
    for (const auto& s : in["sequences"]) {
      std::vector<teach::Action> actions;
      for (const auto& a : s["actions"])
        actions.push_back({a["text"].get<std::string>(),
                           teach::generate::seconds_to_frames(a["seconds"].get<double>(), "", model.fps())});
      teach::GenerateOptions opt;
      opt.seed = s.value("seed", uint64_t(0));
      opt.threads = 1;
      const auto m = model.generate(actions, opt);
      motions.push_back({{"frames", m.frames}, {"joints", m.joints}});
    }
    const auto enc = teach::SentenceEncoder::load();
    nlohmann::json tokens = nlohmann::json::array();
    for (const auto& t : sentences) {
      nlohmann::json ids = nlohmann::json::array();
      for (const auto& [piece, id] : enc.tokens(t.get<std::string>())) ids.push_back(id);
      tokens.push_back(ids);
    }
    std::cout << nlohmann::json{{"motions", motions}, {"tokens", tokens}}.dump() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "web_reference: %s\n", e.what());
    return 1;
  }
}
