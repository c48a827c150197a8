// tinygltf's implementation for the WebAssembly build (natively Debian's libtinygltf provides
// it), without its image codecs (src/wasm/CMakeLists.txt defines TINYGLTF_NO_STB_IMAGE*).
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
