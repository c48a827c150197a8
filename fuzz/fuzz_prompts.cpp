// Prompt files (teach generate --input): the first byte picks the kind (.json FlowMDM,
// .csv, text lines), the rest is the file. The same bytes, split at NULs, are also tried as
// command-line TEXT SECONDS arguments.
#include "fuzz_util.h"
#include "teach/teach.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace teach::generate;
  if (size == 0) return 0;
  static const char* kExt[] = {".json", ".csv", ".txt"};
  const auto path = teach::fuzz::scratch_file(kExt[data[0] % 3]);
  teach::fuzz::write_bytes(path, data + 1, size - 1);
  auto check = [](const std::vector<Action>& actions) {
    if (actions.empty()) teach::fuzz::invariant_failed("no actions were accepted without an error");
    for (const auto& a : actions)
      if (a.frames < 0 || a.frames > 108000) teach::fuzz::invariant_failed("an action's length is out of range");
  };
  std::vector<Action> actions;
  if (teach::fuzz::refused_cleanly([&] { actions = actions_from_file(path); })) check(actions);
  std::filesystem::remove(path);
  std::vector<std::string> args;
  std::string cur;
  for (size_t i = 1; i < size; ++i) {
    if (data[i] == 0)
      args.push_back(std::move(cur)), cur.clear();
    else
      cur += char(data[i]);
  }
  args.push_back(cur);
  if (teach::fuzz::refused_cleanly([&] { actions = actions_from_args(args); })) check(actions);
  return 0;
}
