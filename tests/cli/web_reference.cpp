// The native side of ctest web.node: for the prompt sequences of a JSON file ({"sequences":
// [{"actions": [{"text", "seconds"}], "seed"}]}) and the sentences of another (a JSON array) prints
// {"motions": [{"frames", "joints": [...]}], "tokens": [[ids]]} from the native core (the
// shipped model, USE-Lite with ICU's NFKC): what teach.wasm must reproduce.
// With --bvh it reads a BVH (the site's download) with teach's own BVH reader instead and
// compares its joint positions with the native joints of the file's first sequence (Y up,
// metres): it prints "bvh: F frames, J joints, max |position - native| = E m" and fails above TOL.
// Usage: web_reference SEQUENCES.json SENTENCES.json
//        web_reference --bvh FILE.bvh SEQUENCES.json TOL
//        web_reference --time SEQUENCES.json RUNS   (bench/web_bench.sh: the median ms of generating
//        the first sequence natively, one thread, in process, after one warm-up run)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "teach/body/skeleton.h"
#include "teach/formats/bvh.h"
#include "teach/teach.hpp"

namespace {

std::vector<teach::Action> actions_of(const nlohmann::json& s, double fps) {
  std::vector<teach::Action> actions;
  for (const auto& a : s["actions"])
    actions.push_back({a["text"].get<std::string>(), teach::seconds_to_frames(a["seconds"].get<double>(), "", fps)});
  return actions;
}

int check_bvh(const char* bvh_file, const char* sequences, double tol) {
  std::ifstream f(sequences);
  const auto in = nlohmann::json::parse(f);
  const auto model = teach::Model::load();
  const auto& s = in["sequences"][0];
  teach::GenerateOptions opt;
  opt.seed = s.value("seed", uint64_t(0));
  opt.threads = 1;
  const auto m = model.generate(actions_of(s, model.fps()), opt);
  const auto bvh = teach::formats::load_bvh(bvh_file);
  const auto poses = teach::formats::bvh_global_positions(bvh);
  if (bvh.frames != m.frames) {
    std::printf("bvh: %lld frames, native %lld\n", (long long)bvh.frames, (long long)m.frames);
    return 1;
  }
  const auto& C = teach::body::kZupToYup;
  double worst = 0;
  for (int64_t t = 0; t < m.frames; ++t)
    for (int j = 0; j < teach::body::kNumJoints; ++j) {
      const int b = bvh.find_joint(teach::body::kJointNames[j]);
      if (b < 0) {
        std::printf("bvh: no joint %s\n", std::string(teach::body::kJointNames[j]).c_str());
        return 1;
      }
      const double* p = &m.joints[size_t((t * teach::body::kNumJoints + j) * 3)];
      const auto& q = poses[size_t(t)].positions[size_t(b)];
      const double y[3] = {C[0][0] * p[0] + C[0][1] * p[1] + C[0][2] * p[2],
                           C[1][0] * p[0] + C[1][1] * p[1] + C[1][2] * p[2],
                           C[2][0] * p[0] + C[2][1] * p[1] + C[2][2] * p[2]};
      worst = std::max({worst, std::abs(q.x - y[0]), std::abs(q.y - y[1]), std::abs(q.z - y[2])});
    }
  std::printf("bvh: %lld frames, %zu joints, max |position - native| = %.2e m\n", (long long)bvh.frames,
              bvh.joints.size(), worst);
  return worst <= tol ? 0 : 1;
}

int time_generation(const char* sequences, int runs) {
  std::ifstream f(sequences);
  const auto in = nlohmann::json::parse(f);
  const auto model = teach::Model::load();
  const auto actions = actions_of(in["sequences"][0], model.fps());
  teach::GenerateOptions opt;
  opt.threads = 1;
  std::vector<double> ms;
  for (int i = 0; i <= runs; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto m = model.generate(actions, opt);
    const double d = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (i > 0) ms.push_back(d);
  }
  std::sort(ms.begin(), ms.end());
  std::printf("%.2f\n", ms.size() % 2 ? ms[ms.size() / 2] : (ms[ms.size() / 2 - 1] + ms[ms.size() / 2]) / 2);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--time") return time_generation(argv[2], std::atoi(argv[3]));
  if (argc == 5 && std::string(argv[1]) == "--bvh") {
    try {
      return check_bvh(argv[2], argv[3], std::atof(argv[4]));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "web_reference: %s\n", e.what());
      return 1;
    }
  }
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
      const auto actions = actions_of(s, model.fps());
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
