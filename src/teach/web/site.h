// The static site of `teach web-export DIR`: teach serve's timeline app in local mode (the
// generation runs in the page on teach.wasm; the BVH / GLB / npz downloads are made there too),
// teach.js + teach.wasm (the WebAssembly build, src/wasm), the weights (web_weights.h), three.js
// for the player and a README on hosting it. No external URLs: every file the page asks for is
// in DIR, by a relative path.
//   DIR/index.html  teach.js  teach.wasm  three.module.min.js  README.md
//   DIR/weights/manifest.json  teach.safetensors  use/{model.json, weights.bin, vocab.json, package.json}
// weights/manifest.json: {"format": "teach-web-weights", "version" (a hash of every file: the
// browser cache key), "precision", "files": {name: bytes}, "wasm_bytes", "three_bytes"}.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "teach/formats/web_weights.h"

namespace teach::web {

struct SiteOptions {
  std::filesystem::path model;         // the model file (safetensors)
  std::filesystem::path text_encoder;  // USE-Lite's dist/ folder (empty: the default)
  std::filesystem::path wasm_dir;      // holding teach.js and teach.wasm
  std::filesystem::path three;         // three.module.min.js (empty: the npm cache's)
  formats::WebPrecision precision = formats::WebPrecision::compact;
};

struct SiteFile {
  std::string path;  // relative to the site's folder
  uint64_t bytes = 0;
};

// Writes the site into `dir` (created; files there are replaced); returns its files.
std::vector<SiteFile> write_site(const std::filesystem::path& dir, const SiteOptions& opt);

}  // namespace teach::web
