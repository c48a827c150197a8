#include "teach/core/data_dir.h"

#include <dlfcn.h>

#include <cstdlib>

#include "teach/core/error.h"

namespace teach {
namespace {

std::filesystem::path program_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

// The candidates of data_dir(), in order: installed (<prefix>/lib or bin -> <prefix>/share/teach),
// then a build tree or a wheel (the folder itself holds share/teach).
std::vector<std::filesystem::path> data_candidates() {
  std::vector<std::filesystem::path> out;
  for (const auto& d : {code_dir(), program_dir()}) {
    if (d.empty()) continue;
    out.push_back(d.parent_path() / "share" / "teach");
    out.push_back(d / "share" / "teach");
    out.push_back(d.parent_path().parent_path() / "share" / "teach");  // a build tree's tests/ and python/teach/
  }
  return out;
}

}  // namespace

std::filesystem::path code_dir() {
  Dl_info info{};
  std::error_code ec;
  if (dladdr(reinterpret_cast<void*>(&code_dir), &info) && info.dli_fname && *info.dli_fname) {
    const auto p = std::filesystem::canonical(info.dli_fname, ec);
    if (!ec) return p.parent_path();
  }
  return program_dir();
}

std::vector<std::filesystem::path> plugin_dirs() {
  std::vector<std::filesystem::path> out;
  for (const auto& d : {code_dir(), program_dir()}) {
    if (d.empty()) continue;
    // Installed: <prefix>/lib/teach (from lib/ or bin/); a build tree: the folder of the plugins is
    // the code's, or one or two above it (tests/, python/teach/); a wheel: beside the module.
    for (const auto& p :
         {d, d / "teach", d.parent_path() / "lib" / "teach", d.parent_path(), d.parent_path().parent_path()})
      out.push_back(p);
  }
  return out;
}

std::filesystem::path data_dir() {
  if (const char* d = std::getenv("TEACH_DATA_DIR"); d && *d) return d;
  std::string tried;
  for (const auto& c : data_candidates()) {
    std::error_code ec;
    if (std::filesystem::is_directory(c / "models", ec)) return c;
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  throw Error(
      "teach's data folder (share/teach: models, text encoder, three.js) was not found next to the library "
      "(looked in " +
      tried + "); set TEACH_DATA_DIR to it");
}

std::filesystem::path data_file(const std::filesystem::path& rel, const char* what) {
  const auto dir = data_dir();
  auto p = dir / rel;
  std::error_code ec;
  if (!std::filesystem::exists(p, ec))
    throw Error(std::string(what) + " not found: no " + p.string() + " in teach's data folder (run scripts/setup.sh " +
                "for a build tree, or set TEACH_DATA_DIR to a folder that has it)");
  return p;
}

}  // namespace teach
