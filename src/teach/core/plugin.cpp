#include "teach/core/plugin.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <vector>

#include "teach/core/data_dir.h"
#include "teach/core/error.h"

namespace teach {
namespace {}  // namespace

void* plugin_symbol(const std::string& plugin, const char* name, const std::string& purpose) {
  static std::mutex mu;
  static std::map<std::string, void*> handles;
  std::lock_guard<std::mutex> lock(mu);
  void*& h = handles[plugin];
  const std::string file = "lib" + plugin + ".so";
  if (!h) {
    std::string tried;
    for (const auto& dir : plugin_dirs()) {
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
    if (!h) throw Error(file + " (" + purpose + ") not found in " + tried + " (it belongs next to libteach)");
  }
  void* s = dlsym(h, name);
  if (!s) throw Error(file + " (" + purpose + ") has no " + name + ": it belongs to another teach version");
  return s;
}

}  // namespace teach
