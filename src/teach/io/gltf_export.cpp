#include "teach/io/gltf_export.h"

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/plugin.h"

extern "C" std::string teach_gltf_glb_bytes_v1(const teach::io::MotionResult& m);  // the teach_gltf plugin

namespace teach::io {

std::string glb_bytes(const MotionResult& m) {
#if TEACH_PLUGINS
  using Fn = std::string (*)(const MotionResult&);
  static const Fn fn = reinterpret_cast<Fn>(plugin_symbol("teach_gltf", "teach_gltf_glb_bytes_v1", "GLB output, needs tinygltf"));
  return fn(m);
#else
  return teach_gltf_glb_bytes_v1(m);
#endif
}

void write_glb(const std::filesystem::path& path, const MotionResult& m) {
  std::string bytes;
  try {
    bytes = glb_bytes(m);
  } catch (const Error& e) {
    throw Error(path.string() + ": cannot write: " + e.what());
  }
  write_file_atomic(path, bytes);
}

}  // namespace teach::io
