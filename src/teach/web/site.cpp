#include "teach/web/site.h"

#include <cstdio>
#include <map>

#include <nlohmann/json.hpp>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/core/mapped_file.h"
#include "teach/formats/model_file.h"
#include "teach/formats/request.h"
#include "teach/io/html_viewer.h"
#include "teach/serve/web_app.h"
#include "teach/text/use_lite.h"

namespace teach::web {
namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& p, InputKind kind) {
  const auto f = MappedFile::open(p, kind);
  return std::string(f->data(), f->size());
}

uint64_t fnv1a(uint64_t h, std::string_view s) {
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

const char* kReadme = R"(# teach in the browser

This folder is a static site: the timeline app of `teach serve`, with the generation running in
the page (teach.wasm: the torch-free core built with emscripten, single-threaded, WebAssembly
SIMD128). Nothing is sent anywhere; the page loads only the files in this folder.

## Hosting

Serve the folder with any static web server and open its address, for example

    python3 -m http.server 8000 --bind 127.0.0.1 --directory .    # then http://127.0.0.1:8000/

or copy it to any static host (GitHub Pages, an S3 bucket, nginx, ...). Opening index.html from
file:// does not work: browsers do not let a file:// page fetch the weights.

- `.wasm` should be served as `application/wasm` (most servers do; the page works without it).
- No special headers are needed: the build is single-threaded, so the site does not need
  cross-origin isolation (COOP/COEP).
- Let the server send caching headers for `weights/` and `teach.wasm` if it can; the page also
  keeps the weights in the browser's Cache Storage (keyed by the weights' version), so a second
  visit does not download them again.

## What the browser needs

WebAssembly with SIMD128 (Chrome/Edge 91+, Firefox 89+, Safari 16.4+) and WebGL for the player.

## Files

- `index.html`: the app (local mode); `teach.js` + `teach.wasm`: the core and its JS API
  (`await teach.load({base: "weights/"})`, `model.generate([{text, seconds}], {seed})` gives
  Float64Arrays of joints, rotations and translation; `model.file("bvh" | "glb" | "npz")`);
- `weights/`: the TEACH model and the USE-Lite text encoder (`manifest.json` lists them);
- `three.module.min.js`: three.js for the player.
)";

}  // namespace

std::vector<SiteFile> write_site(const fs::path& dir, const SiteOptions& opt) {
  for (const char* f : {"teach.js", "teach.wasm"})
    if (!fs::exists(opt.wasm_dir / f))
      throw Error("web-export: no " + std::string(f) + " in " + opt.wasm_dir.string() +
                  " (build the teach_wasm target: it needs Debian's emscripten, scripts/setup.sh installs it)");
  const fs::path use_dir = opt.text_encoder.empty() ? text::UseLiteEncoder::default_model_dir() : opt.text_encoder;
  const fs::path three = opt.three.empty() ? io::three_module_path() : opt.three;
  const auto meta = formats::read_model_file(opt.model).meta;
  if (meta.text_encoder.name != "use-lite")
    throw Error("web-export: " + opt.model.string() + " needs the text encoder " + meta.text_encoder.describe() +
                "; the web build has USE-Lite only");
  // Loading the encoder checks the folder and that it is the one the model was trained with.
  const text::UseLiteEncoder use(use_dir);
  formats::check_text_encoder(meta, use.id(), opt.model.string());

  std::map<std::string, std::string> files;  // path -> bytes
  files["teach.js"] = read_all(opt.wasm_dir / "teach.js", InputKind::viewer_asset);
  files["teach.wasm"] = read_all(opt.wasm_dir / "teach.wasm", InputKind::model);
  files["three.module.min.js"] = read_all(three, InputKind::viewer_asset);
  files["weights/teach.safetensors"] = formats::pack_model(opt.model, opt.precision);
  auto tfjs = formats::pack_tfjs(use_dir / "model.json", opt.precision);
  files["weights/use/model.json"] = std::move(tfjs.model_json);
  files["weights/use/weights.bin"] = std::move(tfjs.weights);
  files["weights/use/vocab.json"] = read_all(use_dir / "vocab.json", InputKind::text_encoder);
  files["weights/use/package.json"] = read_all(use_dir.parent_path() / "package.json", InputKind::text_encoder);

  uint64_t h = 1469598103934665603ull;
  nlohmann::json sizes = nlohmann::json::object();
  for (const auto& [p, b] : files) {
    h = fnv1a(fnv1a(h, p), b);
    if (p.rfind("weights/", 0) == 0) sizes[p.substr(8)] = b.size();
  }
  char version[17];
  std::snprintf(version, sizeof version, "%016llx", static_cast<unsigned long long>(h));
  files["weights/manifest.json"] = nlohmann::json{{"format", "teach-web-weights"},
                                                  {"version", version},
                                                  {"precision", formats::to_string(opt.precision)},
                                                  {"files", sizes},
                                                  {"wasm_bytes", files["teach.wasm"].size()},
                                                  {"three_bytes", files["three.module.min.js"].size()}}
                                       .dump(1);

  nlohmann::json vocab = nlohmann::json::array();
  for (const auto& v : meta.vocabulary.entries) vocab.push_back(v.text);
  const formats::Limits limits;
  const nlohmann::json init = {
      {"limits", limits.to_json()},
      {"models",
       nlohmann::json::array({{{"label", std::string(to_string(meta.config.method))}, {"vocabulary", vocab}}})},
      {"local",
       {{"script", "teach.js"}, {"wasm", "teach.wasm"}, {"weights", "weights/"}, {"three", "three.module.min.js"}}}};
  files["index.html"] = serve::web_app_html(init);
  files["README.md"] = kReadme;

  std::vector<SiteFile> out;
  for (const auto& [p, b] : files) {
    const fs::path path = dir / p;
    fs::create_directories(path.parent_path());
    write_file_atomic(path, b);
    out.push_back({p, b.size()});
  }
  return out;
}

}  // namespace teach::web
