// The folder setup caches what it fetches at install time (npm packages: the USE-Lite weights,
// three.js): ${TEACH_CACHE:-$HOME/.cache/teach}/npm, as scripts/setup_npm.sh writes it.
#pragma once

#include <cstdlib>
#include <filesystem>

namespace teach {

inline std::filesystem::path npm_cache_dir() {
  std::filesystem::path cache;
  if (const char* c = std::getenv("TEACH_CACHE"); c && *c)
    cache = c;
  else if (const char* h = std::getenv("HOME"); h && *h)
    cache = std::filesystem::path(h) / ".cache" / "teach";
  else
    cache = std::filesystem::path(".cache") / "teach";
  return cache / "npm";
}

}  // namespace teach
