#include "teach/io/gltf_export.h"

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/plugin.h"

namespace teach::io {

std::string glb_bytes(const body::MotionResult& m) {
#if TEACH_PLUGINS
  static const GltfBackend* b = reinterpret_cast<const GltfBackend* (*)()>(
      plugin_symbol("teach_gltf", "teach_gltf_backend_v1", "GLB output, needs tinygltf"))();
#else
  static const GltfBackend* b = teach_gltf_backend_v1();
#endif
  return b->glb_bytes(m);
}

void write_glb(const std::filesystem::path& path, const body::MotionResult& m) {
  std::string bytes;
  try {
    bytes = glb_bytes(m);
  } catch (const Error& e) {
    throw Error(path.string() + ": cannot write: " + e.what());
  }
  write_file_atomic(path, bytes);
}

}  // namespace teach::io
