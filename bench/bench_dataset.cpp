// Datasets at scale, for bench/train_memory.sh:
//   bench_dataset repeat IN K OUT      OUT holds IN's clips K times over (clip names get "#k";
//                                      segments and pairs follow their clips): a corpus K times
//                                      the size, in the format teach prepare writes
//   bench_dataset load PATH memory|in_file
//                                      loads it as training (in_file) or evaluation (memory)
//                                      does; prints the seconds and the peak RSS as JSON
#include <iostream>

#include "bench_util.h"
#include "teach/data/dataset.h"

namespace {

using namespace teach;

int repeat(const std::string& in, int64_t k, const std::string& out) {
  const auto ds = data::load_dataset(in);
  data::Dataset big;
  big.fps = ds.fps, big.mean = ds.mean, big.std = ds.std, big.meta = ds.meta;
  big.meta["repeated"] = k;
  const auto C = int32_t(ds.clips.size());
  for (int64_t r = 0; r < k; ++r) {
    const int64_t shift = big.total_frames();
    for (auto c : ds.clips) {
      c.name += "#" + std::to_string(r), c.start += shift;
      big.clips.push_back(std::move(c));
    }
    big.rot6d.insert(big.rot6d.end(), ds.rot6d.begin(), ds.rot6d.end());
    big.trans.insert(big.trans.end(), ds.trans.begin(), ds.trans.end());
    for (auto s : ds.segments) {
      s.clip += int32_t(r) * C;
      big.segments.push_back(std::move(s));
    }
    for (auto p : ds.pairs) {
      p.clip += int32_t(r) * C;
      big.pairs.push_back(std::move(p));
    }
  }
  data::save_dataset(out, big);
  std::cout << nlohmann::json{{"clips", big.clips.size()}, {"frames", big.total_frames()}, {"pairs", big.pairs.size()}}
            << "\n";
  return 0;
}

int load(const std::string& path, const std::string& mode) {
  if (mode != "memory" && mode != "in_file") throw Error("bench_dataset load: the mode is memory or in_file");
  const auto t0 = bench::Clock::now();
  const auto ds = data::load_dataset(path, mode == "memory" ? data::FrameStorage::memory : data::FrameStorage::in_file);
  std::cout << nlohmann::json{{"mode", mode},
                              {"frames", ds.total_frames()},
                              {"seconds", bench::seconds_since(t0)},
                              {"peak_rss_mb", bench::peak_rss_mb()}}
            << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> a(argv + 1, argv + argc);
    if (a.size() == 4 && a[0] == "repeat") return repeat(a[1], std::stoll(a[2]), a[3]);
    if (a.size() == 3 && a[0] == "load") return load(a[1], a[2]);
    std::cerr << "usage: bench_dataset repeat IN K OUT | load PATH memory|in_file\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "bench_dataset: " << e.what() << "\n";
    return 1;
  }
}
