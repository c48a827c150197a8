// The JavaScript API of teach.js (appended to emscripten's module factory, createTeachCore):
//
//   const model = await teach.load({ base: "weights/", wasm: "teach.wasm", three: "three.module.min.js" },
//                                  { onProgress: (loaded, total) => ... });
//   const m = model.generate([{ text: "walk", seconds: 3 }, { text: "wave", seconds: 2 }], { seed: 0 });
//   m.joints   // Float64Array frames x 22 x 3 (metres, Z up); m.rotations (x 3 x 3), m.translation (x 3)
//   model.file("bvh")      // Uint8Array of a BVH / GLB / npz / viewer HTML of the last motion
//   model.explain(["walk"]), model.encodeText("walk"), model.tokens("walk")
//
// Texts are normalised to NFKC here (String.prototype.normalize) because the WebAssembly core has
// no ICU. In a browser the files are fetched (with progress, kept in the Cache API when the page
// may use it); under node `base` and `wasm` are paths. Errors are Error objects whose message
// is teach's one-line message (err.code, err.action as teach serve's error bodies).
/* global createTeachCore, module, require, process */
(function (root) {
  "use strict";
  const core = typeof createTeachCore === "function" ? createTeachCore : null;
  const isNode = typeof process === "object" && !!(process.versions && process.versions.node) &&
                 typeof window === "undefined";
  let lastModel = null;
  const WEIGHT_FILES = ["teach.safetensors", "use/model.json", "use/weights.bin", "use/vocab.json", "use/package.json"];

  function normalize(text) { return String(text).normalize("NFKC"); }

  function fail(json) {
    let e = { message: "teach: unknown error" };
    try { e = JSON.parse(json).error; } catch (_) { /* keep the generic message */ }
    const err = new Error(e.message);
    err.code = e.code;
    if (typeof e.action === "number") err.action = e.action;
    return err;
  }

  // Fetches url as bytes, counting bytes as they arrive; a Cache API entry keyed by url (and the
  // manifest's version) is used instead when present.
  async function fetchBytes(url, version, onChunk) {
    if (isNode) {
      const b = require("fs").readFileSync(url);
      onChunk(b.length);
      return new Uint8Array(b.buffer, b.byteOffset, b.length);
    }
    let cache = null;
    try { if (typeof caches !== "undefined" && version) cache = await caches.open("teach-" + version); } catch (_) { cache = null; }
    let r = cache ? await cache.match(url) : undefined;
    const cached = !!r;
    if (!r) {
      r = await fetch(url);
      if (!r.ok) throw new Error("teach: " + url + ": " + r.status + " " + r.statusText);
    }
    const body = r.clone ? r.clone() : r;
    const parts = [];
    let n = 0;
    const reader = body.body ? body.body.getReader() : null;
    if (reader) {
      for (;;) {
        const { done, value } = await reader.read();
        if (done) break;
        parts.push(value);
        n += value.length;
        onChunk(value.length);
      }
    } else {
      const b = new Uint8Array(await body.arrayBuffer());
      parts.push(b);
      n = b.length;
      onChunk(n);
    }
    if (cache && !cached) { try { await cache.put(url, r); } catch (_) { /* quota: load again next time */ } }
    const out = new Uint8Array(n);
    let at = 0;
    for (const p of parts) { out.set(p, at); at += p.length; }
    return out;
  }

  function join(base, name) { return base === "" || base.endsWith("/") ? base + name : base + "/" + name; }

  class Model {
    constructor(m) {
      this.module = m;
      this.info = JSON.parse(this.call("teach_wasm_info", "string", [], []));
      this.vocabulary = this.info.vocabulary;
      this.fps = this.info.fps;
    }
    call(name, ret, types, args) {
      const r = this.module.ccall(name, ret === "string" ? "number" : ret, types, args);
      if (ret === "string") {
        if (!r) throw fail(this.module.UTF8ToString(this.module._teach_wasm_error()));
        return this.module.UTF8ToString(r);
      }
      return r;
    }
    // actions: [{text, seconds}] (or {text, frames}); opts: seed, slerp (frames; null: the
    // model's), align ("full" | "translation" | "none"), mean, ground (default true).
    generate(actions, opts = {}) {
      const body = { actions: actions.map((a) => ({ text: normalize(a.text),
                                                    seconds: a.seconds !== undefined ? a.seconds : a.frames / this.fps })),
                     seed: opts.seed || 0, align: opts.align || "full", mean: !!opts.mean,
                     ground: opts.ground === undefined ? true : !!opts.ground };
      if (opts.slerp !== undefined && opts.slerp !== null) body.slerp = opts.slerp;
      const frames = this.call("teach_wasm_generate", "number", ["string"], [JSON.stringify(body)]);
      if (frames < 0) throw fail(this.module.UTF8ToString(this.module._teach_wasm_error()));
      const view = (which, per) => {
        const p = this.module._teach_wasm_result(which) / 8;
        return this.module.HEAPF64.slice(p, p + frames * per);
      };
      return { fps: this.fps, frames: frames, texts: body.actions.map((a) => a.text),
               joints: view(0, 66), rotations: view(1, 198), translation: view(2, 3) };
    }
    // The last motion as "bvh", "glb", "npz" or "html" (the player page).
    file(format) {
      const n = this.call("teach_wasm_export", "number", ["string"], [format]);
      if (n < 0) throw fail(this.module.UTF8ToString(this.module._teach_wasm_error()));
      const p = this.module._teach_wasm_bytes();
      return this.module.HEAPU8.slice(p, p + n);
    }
    explain(prompts) {
      return JSON.parse(this.call("teach_wasm_explain", "string", ["string"],
                                  [JSON.stringify({ prompts: prompts.map(normalize) })])).prompts;
    }
    // Generation keeps each text's encoding (as the native core does); this forgets them.
    clearTextCache() { this.module._teach_wasm_clear_text_cache(); }
    tokens(text) { return JSON.parse(this.call("teach_wasm_tokens", "string", ["string"], [normalize(text)])); }
    encodeText(text) {
      const p = this.module.ccall("teach_wasm_encode_text", "number", ["string"], [normalize(text)]);
      if (!p) throw fail(this.module.UTF8ToString(this.module._teach_wasm_error()));
      return this.module.HEAPF32.slice(p / 4, p / 4 + this.info.sentence_dim);
    }
  }

  // urls: base (the weights folder, default "weights/"), wasm (default "teach.wasm"), three (the
  // three.js module build for the player page; optional). opts.onProgress(loaded, total),
  // opts.kernels.
  async function load(urls = {}, opts = {}) {
    if (!core) throw new Error("teach: teach.js was loaded without its module factory");
    const base = urls.base !== undefined ? urls.base : "weights/";
    const progress = opts.onProgress || (() => {});
    const manifest = JSON.parse(new TextDecoder().decode(await fetchBytes(join(base, "manifest.json"), null, () => {})));
    const sizes = manifest.files || {};
    const wasmUrl = urls.wasm || "teach.wasm";
    const names = WEIGHT_FILES.slice();
    const total = WEIGHT_FILES.reduce((s, f) => s + (sizes[f] || 0), 0) + (manifest.wasm_bytes || 0) + (urls.three ? manifest.three_bytes || 0 : 0);
    let loaded = 0;
    const tick = (n) => { loaded += n; progress(loaded, Math.max(total, loaded)); };
    const version = manifest.version;
    const [wasm, three, ...files] = await Promise.all([
      fetchBytes(wasmUrl, version, tick),
      urls.three ? fetchBytes(urls.three, version, tick) : Promise.resolve(null),
      ...names.map((f) => fetchBytes(join(base, f), version, tick))]);
    // opts.kernels: "wasm" (SIMD128, the default) or "generic" (plain C++; for comparisons).
    const preRun = opts.kernels ? [(mod) => { mod.ENV.TEACH_ISA = opts.kernels; }] : [];
    const m = await core({ wasmBinary: wasm, preRun: preRun, print: () => {},
                           printErr: (s) => console.warn("teach.wasm: " + s) });
    m.FS.mkdirTree("/web/use");
    names.forEach((f, i) => m.FS.writeFile("/web/" + f, files[i]));
    if (three) {
      m.FS.mkdirTree("/npm/node_modules/three/build");
      m.FS.writeFile("/npm/node_modules/three/build/three.module.min.js", three);
    }
    if (m.ccall("teach_wasm_load", "number", ["string"], ["/web"]) !== 0) throw fail(m.UTF8ToString(m._teach_wasm_error()));
    lastModel = new Model(m);
    return lastModel;
  }

  // The sentence embedding of a text under the model loaded last.
  function encodeText(text) {
    if (!lastModel) throw new Error("teach: no model loaded (teach.load first)");
    return lastModel.encodeText(text);
  }

  const api = { load: load, normalize: normalize, encodeText: encodeText, Model: Model, createCore: core };
  if (typeof module === "object" && module && module.exports !== undefined) module.exports = api;  // node (CommonJS)
  root.teach = api;
})(typeof globalThis !== "undefined" ? globalThis : this);
