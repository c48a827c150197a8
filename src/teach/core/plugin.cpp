#include "teach/core/plugin.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <vector>

#include "teach/core/error.h"

namespace teach {
namespace {

std::vector<std::filesystem::path> search_dirs() {
  std::vector<std::filesystem::path> dirs;
  if (const char* d = std::getenv("TEACH_PLUGIN_DIR"); d && *d) dirs.emplace_back(d);
  Dl_info info{};
  std::error_code ec;
  if (dladdr(reinterpret_cast<void*>(&plugin_symbol), &info) && info.dli_fname && *info.dli_fname) {
    const auto p = std::filesystem::canonical(info.dli_fname, ec);
    if (!ec) dirs.push_back(p.parent_path());
  }
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path());
#ifdef TEACH_PLUGIN_BUILD_DIR
  dirs.emplace_back(TEACH_PLUGIN_BUILD_DIR);
#endif
  return dirs;
}

}  // namespace

void* plugin_symbol(const std::string& plugin, const char* name, const std::string& purpose) {
  static std::mutex mu;
  static std::map<std::string, void*> handles;
  std::lock_guard<std::mutex> lock(mu);
  void*& h = handles[plugin];
  const std::string file = "lib" + plugin + ".so";
  if (!h) {
    std::string tried;
    for (const auto& dir : search_dirs()) {
      const auto path = dir / file;
      if (!std::filesystem::exists(path)) {
        tried += (tried.empty() ? "" : ", ") + dir.string();
        continue;
      }
      h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!h) {
        const char* why = dlerror();
        throw Error("cannot load " + path.string() + " (" + purpose +
                    "): " + printable(why ? why : "unknown error", 300));
      }
      break;
    }
    if (!h) throw Error(file + " (" + purpose + ") not found in " + tried + " (set TEACH_PLUGIN_DIR to its folder)");
  }
  void* s = dlsym(h, name);
  if (!s) throw Error(file + " (" + purpose + ") has no " + name + ": it belongs to another teach version");
  return s;
}

}  // namespace teach
