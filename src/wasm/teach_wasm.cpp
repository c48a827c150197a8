// The C functions teach.wasm exports (src/wasm/api.js wraps them as the `teach` JS API). One
// model per module instance, single-threaded. Strings in and out are UTF-8; a function that
// fails returns -1 / nullptr and teach_wasm_error() holds {"error": {"code", "message"[,
// "action"]}}, the same shape as teach serve's error bodies (src/teach/serve/request.h), so the
// web app reports both alike.
#include <emscripten/emscripten.h>
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/formats/bvh.h"
#include "teach/formats/model_file.h"
#include "teach/formats/request.h"
#include "teach/formats/web_weights.h"
#include "teach/generate/generator.h"
#include "teach/infer/kernels.h"
#include "teach/io/bvh_export.h"
#include "teach/io/format_registry.h"
#include "teach/io/gltf_export.h"
#include "teach/io/html_viewer.h"
#include "teach/io/result_npz.h"
#include "teach/text/use_lite.h"
#include "teach/text/vocabulary.h"

namespace fs = std::filesystem;
using namespace teach;

namespace {

struct State {
  std::shared_ptr<text::TextEncoder> text;
  std::shared_ptr<text::UseLiteEncoder> use;  // the same encoder, for its tokenizer
  std::unique_ptr<generate::Generator> gen;
  body::MotionResult motion;
  bool has_motion = false;
  std::string error, out;
  std::vector<float> floats;
  formats::Limits limits;
};
State& st() {
  static State s;
  return s;
}

void set_error(const std::string& code, const std::string& message, int action = -1) {
  nlohmann::json e = {{"code", code}, {"message", message}};
  if (action >= 0) e["action"] = action;
  st().error = nlohmann::json{{"error", e}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary | std::ios::ate);
  if (!f) throw Error("cannot read " + p.string());
  std::string b(size_t(f.tellg()), '\0');
  f.seekg(0);
  if (!f.read(b.data(), std::streamsize(b.size()))) throw Error("cannot read " + p.string());
  return b;
}

// One write() call: MEMFS then sizes the file once (a stream's chunked writes grow it by 1/8
// at a time, copying it each time: a quarter of a second for the 28 MB of USE-Lite).
void write_bytes(const fs::path& p, std::string_view b) {
  fs::create_directories(p.parent_path());
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw Error("cannot write " + p.string());
  const ssize_t n = ::write(fd, b.data(), b.size());
  ::close(fd);
  if (n != ssize_t(b.size())) throw Error("cannot write " + p.string());
}

// Runs f; a teach::Error or formats::ApiError becomes the error JSON and `fail` is returned.
template <class F, class R>
R guarded(F&& f, R fail) {
  try {
    return f();
  } catch (const formats::ApiError& e) {
    set_error(e.code, e.message, e.action ? *e.action : -1);
  } catch (const std::exception& e) {
    set_error("error", e.what());
  }
  return fail;
}

const generate::Generator& gen() {
  if (!st().gen) throw Error("no model loaded (teach.load first)");
  return *st().gen;
}

}  // namespace

extern "C" {

EMSCRIPTEN_KEEPALIVE const char* teach_wasm_error() { return st().error.c_str(); }

// `dir` holds the site's weights (teach web-export: teach.safetensors, use/{model.json,
// weights.bin, vocab.json, package.json}) in either precision; they are widened to float32 files
// under /teach-f32 and loaded from there (the intermediate copies are removed).
EMSCRIPTEN_KEEPALIVE int teach_wasm_load(const char* dir_c) {
  return guarded(
      [&] {
        const fs::path dir = dir_c, out = "/teach-f32";
        write_bytes(out / "model.safetensors",
                    formats::unpack_model(read_bytes(dir / "teach.safetensors"), (dir / "teach.safetensors").string()));
        fs::remove(dir / "teach.safetensors");
        const auto use =
            formats::unpack_tfjs(read_bytes(dir / "use" / "model.json"), read_bytes(dir / "use" / "weights.bin"),
                                 (dir / "use" / "model.json").string());
        fs::remove(dir / "use" / "weights.bin");
        write_bytes(out / "use" / "dist" / "model.json", use.model_json);
        write_bytes(out / "use" / "dist" / "weights.f32.bin", use.weights);
        fs::copy_file(dir / "use" / "vocab.json", out / "use" / "dist" / "vocab.json",
                      fs::copy_options::overwrite_existing);
        fs::copy_file(dir / "use" / "package.json", out / "use" / "package.json", fs::copy_options::overwrite_existing);
        auto use_enc = std::make_shared<text::UseLiteEncoder>(out / "use" / "dist");
        st().use = use_enc;
        st().text = std::make_shared<text::CachedTextEncoder>(use_enc);
        st().gen = std::make_unique<generate::Generator>(out / "model.safetensors", st().text);
        return 0;
      },
      -1);
}

// {"fps", "past_frames", "slerp_window", "sentence_dim", "kernels", "limits", "vocabulary": [text]}
EMSCRIPTEN_KEEPALIVE const char* teach_wasm_info() {
  return guarded(
      [&]() -> const char* {
        const auto& g = gen();
        nlohmann::json vocab = nlohmann::json::array();
        for (const auto& v : g.meta().vocabulary.entries) vocab.push_back(v.text);
        st().out = nlohmann::json{
            {"fps", g.meta().fps},
            {"past_frames", g.model_config().past_frames()},
            {"slerp_window", g.meta().slerp_window},
            {"method", std::string(to_string(g.method()))},
            {"sentence_dim", g.text_encoder().sentence_dim()},
            {"kernels", infer::kernels().name},
            {"limits", st().limits.to_json()},
            {"vocabulary",
             vocab}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
        return st().out.c_str();
      },
      static_cast<const char*>(nullptr));
}

// A request as POST /v1/generate takes it ({"actions": [{"text", "seconds"}], "seed", "slerp",
// "align", "mean", "ground"}; "model", "samples" and "format" are ignored); the texts must already be in
// NFKC (api.js normalises them). Returns the frames; the motion stays for teach_wasm_result and
// teach_wasm_export.
EMSCRIPTEN_KEEPALIVE int teach_wasm_generate(const char* body) {
  return guarded(
      [&] {
        const auto& g = gen();
        // The site's formats (a "format" key is checked against them, then ignored).
        std::vector<formats::ServedFormat> served;
        for (const auto& s : io::format_specs())
          if (s.on_web) served.push_back({s.name, s.content_type});
        const formats::GenerateRequest r = formats::parse_generate_request(body, st().limits, served);
        std::vector<teach::Action> actions;
        for (size_t i = 0; i < r.actions.size(); ++i) {
          try {
            actions.push_back({r.actions[i].first, teach::seconds_to_frames(r.actions[i].second, "", g.meta().fps)});
          } catch (const Error& e) {
            throw formats::ApiError{422, "invalid_action", "actions[" + std::to_string(i) + "]: " + e.what(), int(i)};
          }
        }
        generate::GenerateOptions opt;
        opt.slerp_window = r.slerp ? *r.slerp : g.meta().slerp_window;
        opt.align = r.align;
        opt.mean = r.mean;
        opt.seed = r.seed;
        opt.ground = r.ground;
        opt.threads = 1;
        try {
          g.validate(actions, opt);
        } catch (const Error& e) {
          throw formats::ApiError{422, "invalid_actions", e.what()};
        }
        st().motion = g.generate(actions, opt);
        st().has_motion = true;
        return int(st().motion.frames);
      },
      -1);
}

// The last motion's arrays (float64): 0 joints (T,22,3), 1 rotations (T,22,3,3), 2 translation (T,3).
EMSCRIPTEN_KEEPALIVE const double* teach_wasm_result(int which) {
  if (!st().has_motion) return nullptr;
  const auto& m = st().motion;
  return which == 0 ? m.joints.data() : which == 1 ? m.rots.data() : which == 2 ? m.transl.data() : nullptr;
}

// The last motion as a file: "bvh", "glb", "npz" or "html" (the viewer, three.js read from
// the in-memory /npm/node_modules/three/build api.js writes). Returns the byte count; the bytes
// are at teach_wasm_bytes() until the next call.
EMSCRIPTEN_KEEPALIVE int teach_wasm_export(const char* format) {
  return guarded(
      [&] {
        if (!st().has_motion) throw Error("nothing generated yet");
        const std::string f = format;
        const auto& m = st().motion;
        // The registry's formats the site offers (io/format_registry.h); the viewer reads
        // three.js from the in-memory folder api.js writes.
        std::string known;
        for (const auto& s : io::format_specs()) {
          if (!s.on_web) continue;
          known += (known.empty() ? "" : ", ") + s.name;
          if (s.name != f) continue;
          st().out = f == "html" ? io::html_viewer(m, "/npm/node_modules/three/build") : io::motion_bytes(m, s);
          return int(st().out.size());
        }
        throw Error("unknown format '" + printable(f) + "' (" + known + ")");
      },
      -1);
}

EMSCRIPTEN_KEEPALIVE const char* teach_wasm_bytes() { return st().out.data(); }

// Forgets the texts' encodings (generation caches them per text, as natively): benchmarks time
// a generation that encodes its texts with it.
EMSCRIPTEN_KEEPALIVE void teach_wasm_clear_text_cache() {
  if (auto* c = dynamic_cast<text::CachedTextEncoder*>(st().text.get())) c->clear();
}

// POST /v1/explain's body ({"prompts": [...]}) -> {"prompts": [report]} as teach serve answers.
EMSCRIPTEN_KEEPALIVE const char* teach_wasm_explain(const char* body) {
  return guarded(
      [&]() -> const char* {
        const auto& g = gen();
        const auto prompts = formats::parse_explain_request(body, st().limits);
        nlohmann::json out = nlohmann::json::array();
        for (const auto& r : text::explain_prompts(prompts, g.meta().vocabulary, g.text_encoder(), "teach", 1))
          out.push_back(text::to_json(r));
        st().out = nlohmann::json{{"prompts", out}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
        return st().out.c_str();
      },
      static_cast<const char*>(nullptr));
}

// The token ids of an (NFKC) text: a JSON array.
EMSCRIPTEN_KEEPALIVE const char* teach_wasm_tokens(const char* text) {
  return guarded(
      [&]() -> const char* {
        gen();
        st().out = nlohmann::json(st().use->tokenizer().encode(text)).dump();
        return st().out.c_str();
      },
      static_cast<const char*>(nullptr));
}

// The sentence embedding of an (NFKC) text: sentence_dim floats.
EMSCRIPTEN_KEEPALIVE const float* teach_wasm_encode_text(const char* text) {
  return guarded(
      [&]() -> const float* {
        st().floats = gen().text_encoder().embed({text}, 1);
        return st().floats.data();
      },
      static_cast<const float*>(nullptr));
}

}  // extern "C"
