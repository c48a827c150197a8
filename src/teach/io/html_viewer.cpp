#include "teach/io/html_viewer.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "teach/body/skeleton.h"
#include "teach/core/atomic_file.h"
#include "teach/core/error.h"

namespace teach::io {

namespace {

std::string read_all(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw Error("html viewer: cannot read " + p.string());
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void replace_all(std::string& s, std::string_view from, std::string_view to) {
  for (size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size()))
    s.replace(pos, from.size(), to);
}

bool is_ident(std::string_view s) {
  if (s.empty() || (s[0] >= '0' && s[0] <= '9')) return false;
  for (char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '$'))
      return false;
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

// Turns three's self-contained ES module build (code, then one `export { a as B, ... };`) into
// a classic script that defines `const THREE` as the module namespace. An inline module script
// could not share its bindings with the viewer code without the same rewriting.
std::string three_as_classic_script(std::string src, const std::filesystem::path& from) {
  const std::string bad = "html viewer: " + from.string() + " is not a self-contained three.js module build";
  // The build must import nothing (three >= 0.171 splits into three.core.js + three.module.js).
  for (const char* imp : {"\nimport{", "\nimport {", "\nimport*", "\nimport *", "\nimport\"", "\nimport '"})
    if (src.find(imp) != std::string::npos) throw Error(bad + " (it imports other modules)");
  const size_t ex = src.rfind("export");
  if (ex == std::string::npos) throw Error(bad + " (no export list)");
  size_t open = ex + 6;
  while (open < src.size() && std::isspace(static_cast<unsigned char>(src[open]))) ++open;
  if (open >= src.size() || src[open] != '{') throw Error(bad + " (the last export is not a list)");
  const size_t close = src.find('}', open);
  if (close == std::string::npos) throw Error(bad + " (unterminated export list)");
  size_t tail = close + 1;
  if (tail < src.size() && src[tail] == ';') ++tail;
  if (!trim(std::string_view(src).substr(tail)).empty()) throw Error(bad + " (code after the export list)");

  std::string ns;
  std::string_view list = std::string_view(src).substr(open + 1, close - open - 1);
  size_t count = 0;
  while (!list.empty()) {
    const size_t comma = list.find(',');
    std::string_view item = trim(list.substr(0, comma));
    list = comma == std::string_view::npos ? std::string_view() : list.substr(comma + 1);
    if (item.empty()) continue;
    std::string_view local = item, name = item;
    if (const size_t as = item.find(" as "); as != std::string_view::npos) {
      local = trim(item.substr(0, as));
      name = trim(item.substr(as + 4));
    }
    if (!is_ident(local) || !is_ident(name)) throw Error(bad + " (export entry '" + std::string(item) + "')");
    ns += (count++ ? "," : "") + std::string(name) + ":" + std::string(local);
  }
  if (count < 100) throw Error(bad + " (only " + std::to_string(count) + " exports)");
  src.resize(ex);
  // Inside a <script> element these sequences would end or confuse the element; in the places
  // where they can occur in valid JS (strings, comments, regular expressions) the escaped forms
  // mean the same.
  replace_all(src, "</script", "<\\/script");
  replace_all(src, "<!--", "<\\!--");
  return "const THREE = (function () {\n\"use strict\";\n" + src + "\nreturn Object.freeze({" + ns + "});\n})();\n";
}

void append_number(std::string& out, double v) {
  char buf[32];
  if (std::abs(v) < 5e-5) v = 0;  // no "-0"
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, 4);
  char* end = r.ptr;
  // Trim trailing zeros (and a bare '.').
  while (end > buf && end[-1] == '0') --end;
  if (end > buf && end[-1] == '.') --end;
  out.append(buf, end);
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

// The motion as the page reads it: Y-up joints in metres, 0.1 mm resolution.
std::string motion_json(const MotionResult& m) {
  nlohmann::json head;
  head["format"] = "teach-motion";
  head["version"] = 1;
  head["fps"] = m.fps;
  head["frames"] = m.frames;
  head["up"] = "y";
  head["units"] = "m";
  head["joint_names"] = nlohmann::json::array();
  for (auto n : body::kJointNames) head["joint_names"].push_back(std::string(n));
  head["parents"] = body::kParents;
  head["texts"] = m.texts;
  head["lengths"] = m.lengths;
  std::string s = head.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  s.pop_back();  // '}'
  s += ",\"joints\":[";
  const auto& R = body::kZupToYup;
  for (int64_t t = 0; t < m.frames; ++t) {
    s += t ? ",\n[" : "\n[";
    for (int j = 0; j < body::kNumJoints; ++j) {
      const auto p = m.joint(t, j);
      for (int r = 0; r < 3; ++r) {
        if (j || r) s += ',';
        append_number(s, R[r][0] * p[0] + R[r][1] * p[1] + R[r][2] * p[2]);
      }
    }
    s += ']';
  }
  s += "]}";
  // Safe inside a <script> element; "\/" and "\u0021" are valid JSON escapes.
  replace_all(s, "</", "<\\/");
  replace_all(s, "<!--", "<\\u0021--");
  return s;
}

constexpr const char* kStyle = R"CSS(
*{box-sizing:border-box}
html,body{margin:0;height:100%;overflow:hidden;background:#e9edf2;
  font-family:"DejaVu Sans",system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;color:#1f2933}
#view{position:fixed;inset:0}
#view canvas{display:block;width:100%;height:100%;cursor:grab;touch-action:none}
#view canvas.dragging{cursor:grabbing}
#caption{position:fixed;top:16px;left:50%;transform:translateX(-50%);max-width:calc(100% - 32px);
  padding:10px 18px;border-radius:10px;background:rgba(255,255,255,.86);box-shadow:0 2px 10px rgba(15,23,42,.12);
  display:flex;gap:12px;align-items:baseline;pointer-events:none}
#caption .step{font-size:13px;font-weight:600;color:#e8663d;white-space:nowrap}
#caption .text{font-size:20px;font-weight:600;white-space:nowrap;overflow:hidden;text-overflow:ellipsis}
#brand{position:fixed;top:14px;left:16px;font-size:13px;color:#52606d;letter-spacing:.04em}
#brand b{color:#1f2933}
#panel{position:fixed;left:16px;right:16px;bottom:14px;padding:10px 14px 8px;border-radius:12px;
  background:rgba(255,255,255,.9);box-shadow:0 2px 12px rgba(15,23,42,.14)}
#panel .row{display:flex;align-items:center;gap:12px}
#play{flex:none;width:40px;height:32px;border:0;border-radius:8px;background:#1f2933;color:#fff;font-size:15px;cursor:pointer}
#play:hover{background:#334e68}
#track{flex:1;position:relative}
#scrub{-webkit-appearance:none;appearance:none;display:block;width:100%;height:6px;margin:0;border-radius:3px;cursor:pointer;
  background:linear-gradient(to right,#e8663d 0,#e8663d var(--p,0%),#d3d9e0 var(--p,0%),#d3d9e0 100%)}
#scrub::-webkit-slider-thumb{-webkit-appearance:none;appearance:none;width:16px;height:16px;border-radius:50%;
  background:#e8663d;border:2px solid #fff;box-shadow:0 1px 4px rgba(15,23,42,.35)}
#scrub::-moz-range-thumb{width:12px;height:12px;border-radius:50%;background:#e8663d;border:2px solid #fff;
  box-shadow:0 1px 4px rgba(15,23,42,.35)}
#scrub:focus{outline:none}
#time{flex:none;font-variant-numeric:tabular-nums;font-size:13px;color:#52606d;min-width:104px;text-align:right}
#timeline{display:flex;gap:3px;margin-top:6px;height:30px}
#timeline .seg{flex:1 1 0;min-width:0;border-radius:6px;background:#e4e7eb;color:#52606d;font-size:12px;
  padding:0 8px;display:flex;align-items:center;white-space:nowrap;overflow:hidden;text-overflow:ellipsis;cursor:pointer;
  position:relative;transition:background .15s}
#timeline .seg span{overflow:hidden;text-overflow:ellipsis}
#timeline .seg .fill{position:absolute;left:0;top:0;bottom:0;background:rgba(232,102,61,.18);pointer-events:none}
#timeline .seg.active{background:#fbd6c7;color:#7c2d12;font-weight:600}
#hint{margin-top:5px;font-size:11px;color:#9aa5b1;text-align:right}
#error{display:none;position:fixed;top:70px;left:50%;transform:translateX(-50%);padding:10px 16px;border-radius:8px;
  background:#fde8e8;color:#9b1c1c;font-size:14px}
)CSS";

constexpr const char* kViewer = R"JS(
(function () {
"use strict";
function fail(e) {
  const msg = (e && e.message) ? e.message : String(e);
  console.error("teach-viewer: error " + msg);
  const d = document.getElementById("error");
  d.textContent = "Viewer error: " + msg;
  d.style.display = "block";
}
try {
  const M = JSON.parse(document.getElementById("teach-motion").textContent);
  const T = M.frames, NJ = M.parents.length, fps = M.fps;
  if (!(T > 0) || M.joints.length !== T) throw new Error("motion data: " + M.joints.length + " frames, header says " + T);
  const P = M.joints;  // P[t][3 * j + k], Y up, metres
  const texts = M.texts.length ? M.texts : [""];
  const lengths = M.lengths.length ? M.lengths : [T];
  const starts = [];
  { let s = 0; for (const l of lengths) { starts.push(s); s += l; } }
  const actionAt = (t) => { let a = 0; while (a + 1 < starts.length && t >= starts[a + 1]) ++a; return a; };

  // ---- renderer, scene, lights
  const BG = 0xe9edf2;
  const view = document.getElementById("view");
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.setClearColor(BG, 1);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(BG);
  scene.fog = new THREE.Fog(BG, 7, 19);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x7b8794, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(3, 6, 4);
  scene.add(sun);

  // ---- ground: plane, grid, the root's path and a soft shadow under the body
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(400, 400),
                                new THREE.MeshBasicMaterial({ color: 0xdce2e8, depthWrite: false }));
  ground.rotation.x = -Math.PI / 2;
  ground.renderOrder = -1;  // drawn first and never hides the grid (software depth buffers are coarse)
  scene.add(ground);
  // Grid lines every 0.5 m (1 m ones darker) over the root's range plus 20 m (the fog hides the edge), made of 0.5 m
  // pieces: SwiftShader drops whole lines that cross the camera plane, so no line is long.
  let x0 = Infinity, x1 = -Infinity, z0 = Infinity, z1 = -Infinity;
  for (let t = 0; t < T; ++t) {
    x0 = Math.min(x0, P[t][0]); x1 = Math.max(x1, P[t][0]); z0 = Math.min(z0, P[t][2]); z1 = Math.max(z1, P[t][2]);
  }
  x0 = Math.floor(x0) - 20; x1 = Math.ceil(x1) + 20; z0 = Math.floor(z0) - 20; z1 = Math.ceil(z1) + 20;
  const gridLines = (y, color, opacity, major) => {
    const v = [];
    for (let x = x0; x <= x1 + 1e-9; x += 0.5) {
      if ((Math.abs(x - Math.round(x)) < 1e-9) !== major) continue;
      for (let z = z0; z < z1 - 1e-9; z += 0.5) v.push(x, y, z, x, y, z + 0.5);
    }
    for (let z = z0; z <= z1 + 1e-9; z += 0.5) {
      if ((Math.abs(z - Math.round(z)) < 1e-9) !== major) continue;
      for (let x = x0; x < x1 - 1e-9; x += 0.5) v.push(x, y, z, x + 0.5, y, z);
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.Float32BufferAttribute(v, 3));
    return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color, transparent: true, opacity }));
  };
  scene.add(gridLines(0.001, 0xaab4bf, 0.7, false), gridLines(0.002, 0x8a96a3, 0.8, true));
  const path = new Float32Array(T * 3);
  for (let t = 0; t < T; ++t) { path[3 * t] = P[t][0]; path[3 * t + 1] = 0.004; path[3 * t + 2] = P[t][2]; }
  const pathGeo = new THREE.BufferGeometry();
  pathGeo.setAttribute("position", new THREE.BufferAttribute(path, 3));
  scene.add(new THREE.Line(pathGeo, new THREE.LineBasicMaterial({ color: 0x7b8794 })));
  const sc = document.createElement("canvas");
  sc.width = sc.height = 128;
  { const g = sc.getContext("2d"), r = g.createRadialGradient(64, 64, 0, 64, 64, 64);
    r.addColorStop(0, "rgba(15,23,42,0.35)"); r.addColorStop(1, "rgba(15,23,42,0)");
    g.fillStyle = r; g.fillRect(0, 0, 128, 128); }
  const shadow = new THREE.Mesh(new THREE.PlaneGeometry(1, 1),
    new THREE.MeshBasicMaterial({ map: new THREE.CanvasTexture(sc), transparent: true, depthWrite: false }));
  shadow.rotation.x = -Math.PI / 2;
  shadow.position.y = 0.006;
  scene.add(shadow);

  // ---- the stick figure: a sphere per joint, a cylinder per bone, a head
  const side = (j) => { const n = M.joint_names[j] || ""; return n.startsWith("left") ? 1 : n.startsWith("right") ? 2 : 0; };
  const mats = [0x3e4c59, 0x2f7fd1, 0xe8663d].map((c) => new THREE.MeshPhongMaterial({ color: c, shininess: 40 }));
  const sphere = new THREE.SphereGeometry(1, 20, 14);
  const cylinder = new THREE.CylinderGeometry(1, 1, 1, 14);
  const joints = [], bones = [];
  for (let j = 0; j < NJ; ++j) {
    const s = new THREE.Mesh(sphere, mats[side(j)]);
    s.scale.setScalar(M.joint_names[j] === "head" ? 0.05 : 0.034);
    scene.add(s);
    joints.push(s);
    if (M.parents[j] >= 0) {
      const b = new THREE.Mesh(cylinder, mats[side(j)]);
      scene.add(b);
      bones.push([j, M.parents[j], b]);
    }
  }
  const headJ = M.joint_names.indexOf("head"), neckJ = M.joint_names.indexOf("neck");
  const head = new THREE.Mesh(sphere, mats[0]);
  head.scale.setScalar(0.1);
  scene.add(head);
  const UP = new THREE.Vector3(0, 1, 0), a = new THREE.Vector3(), b = new THREE.Vector3(), d = new THREE.Vector3();
  const jp = (t, j, v) => v.set(P[t][3 * j], P[t][3 * j + 1], P[t][3 * j + 2]);

  // ---- camera: orbits a target that follows the root (smoothed over +-0.5 s)
  const camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, 0.1, 120);
  let meanY = 0;
  for (let t = 0; t < T; ++t) meanY += P[t][1] / T;
  const W = Math.max(1, Math.round(fps / 2)), follow = [];
  for (let t = 0; t < T; ++t) {
    let x = 0, z = 0, n = 0;
    for (let u = Math.max(0, t - W); u <= Math.min(T - 1, t + W); ++u) { x += P[u][0]; z += P[u][2]; ++n; }
    follow.push([x / n, z / n]);
  }
  // First view: three-quarter front of the body at frame 0 (forward = across-hips x up).
  const lh = M.joint_names.indexOf("left_hip"), rh = M.joint_names.indexOf("right_hip");
  let az = 0;
  if (lh >= 0 && rh >= 0) {
    const ax = P[0][3 * lh] - P[0][3 * rh], azz = P[0][3 * lh + 2] - P[0][3 * rh + 2];
    az = Math.atan2(-azz, ax);
  }
  const orbit = { az: az + 0.6, el: 0.22, dist: 4.2 };
  const target = new THREE.Vector3();
  function placeCamera(t) {
    target.set(follow[t][0], Math.max(0.5, meanY * 0.85), follow[t][1]);
    const c = Math.cos(orbit.el);
    camera.position.set(target.x + orbit.dist * c * Math.sin(orbit.az), target.y + orbit.dist * Math.sin(orbit.el),
                        target.z + orbit.dist * c * Math.cos(orbit.az));
    camera.lookAt(target);
  }
  const canvas = renderer.domElement;
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); canvas.classList.add("dragging"); });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    orbit.az -= (e.clientX - drag[0]) * 0.006;
    orbit.el = Math.min(1.45, Math.max(-0.05, orbit.el + (e.clientY - drag[1]) * 0.005));
    drag = [e.clientX, e.clientY];
    dirty = true;
  });
  const endDrag = () => { drag = null; canvas.classList.remove("dragging"); };
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    orbit.dist = Math.min(30, Math.max(1, orbit.dist * Math.exp(e.deltaY * 0.0012)));
    dirty = true;
  }, { passive: false });

  // ---- controls: play/pause, scrub slider, timeline of the prompts
  const playBtn = document.getElementById("play"), scrub = document.getElementById("scrub");
  const timeEl = document.getElementById("time"), stepEl = document.querySelector("#caption .step");
  const textEl = document.querySelector("#caption .text"), timeline = document.getElementById("timeline");
  scrub.max = String(T - 1);
  const segs = texts.map((txt, i) => {
    const s = document.createElement("div");
    s.className = "seg";
    s.style.flexGrow = String(Math.max(1, lengths[i]));
    s.title = txt + " (" + (lengths[i] / fps).toFixed(2) + " s)";
    const fill = document.createElement("div");
    fill.className = "fill";
    const label = document.createElement("span");
    label.textContent = M.texts.length ? (i + 1) + ". " + txt : "";
    s.appendChild(fill);
    s.appendChild(label);
    s.addEventListener("click", () => { setFrame(starts[i]); });
    timeline.appendChild(s);
    return [s, fill];
  });
  let frame = 0, playing = true, dirty = true, current = -1;
  function setFrame(t) {
    frame = Math.min(T - 1, Math.max(0, t | 0));
    for (let j = 0; j < NJ; ++j) jp(frame, j, joints[j].position);
    for (const [j, p, m] of bones) {
      jp(frame, j, a); jp(frame, p, b);
      d.subVectors(a, b);
      const len = d.length();
      m.position.addVectors(a, b).multiplyScalar(0.5);
      if (len > 1e-6) m.quaternion.setFromUnitVectors(UP, d.multiplyScalar(1 / len));
      m.scale.set(0.022, Math.max(len, 1e-4), 0.022);
    }
    if (headJ >= 0 && neckJ >= 0) {
      jp(frame, headJ, a); jp(frame, neckJ, b);
      d.subVectors(a, b).normalize();
      head.position.copy(a).addScaledVector(d, 0.07);
    }
    const pel = P[frame];
    shadow.position.set(pel[0], 0.006, pel[2]);
    const s = 0.9 + 0.6 * Math.max(0, 1.2 - pel[1]);
    shadow.scale.set(s, s, 1);
    const act = actionAt(frame);
    if (act !== current) {
      current = act;
      segs.forEach(([s], i) => s.classList.toggle("active", i === act));
      stepEl.textContent = (act + 1) + " / " + texts.length;
      textEl.textContent = texts[act];
    }
    segs.forEach(([, f], i) => {
      const u = (frame + 1 - starts[i]) / lengths[i];
      f.style.width = (100 * Math.min(1, Math.max(0, u))) + "%";
    });
    scrub.value = String(frame);
    scrub.style.setProperty("--p", (T > 1 ? 100 * frame / (T - 1) : 100) + "%");
    timeEl.textContent = (frame / fps).toFixed(2) + " / " + (T / fps).toFixed(2) + " s";
    dirty = true;
  }
  function setPlaying(p) { playing = p; playBtn.textContent = p ? "\u275A\u275A" : "\u25B6"; playBtn.title = p ? "Pause (space)" : "Play (space)"; }
  playBtn.addEventListener("click", () => setPlaying(!playing));
  scrub.addEventListener("input", () => { setPlaying(false); setFrame(Number(scrub.value)); });
  window.addEventListener("keydown", (e) => {
    if (e.code === "Space") { e.preventDefault(); setPlaying(!playing); }
    else if (e.code === "ArrowRight") { setPlaying(false); setFrame(frame + 1); }
    else if (e.code === "ArrowLeft") { setPlaying(false); setFrame(frame - 1); }
  });
  window.addEventListener("resize", () => {
    renderer.setSize(window.innerWidth, window.innerHeight);
    camera.aspect = window.innerWidth / window.innerHeight;
    camera.updateProjectionMatrix();
    dirty = true;
  });

  function draw() { placeCamera(frame); renderer.render(scene, camera); dirty = false; }
  // A link can open a frame: viewer.html#frame=45 (or #t=1.5), paused with "&paused".
  const hash = window.location.hash;
  const hf = /frame=(\d+)/.exec(hash), ht = /[#&]t=([0-9.]+)/.exec(hash);
  if (!M.texts.length) document.getElementById("caption").style.display = "none";
  setPlaying(!/paused/.test(hash));
  setFrame(hf ? Number(hf[1]) : ht ? Math.round(Number(ht[1]) * fps) : 0);
  draw();
  const gl = renderer.getContext();
  if (gl.isContextLost()) throw new Error("the WebGL context was lost");
  console.log("teach-viewer: ready " + T + " frames");

  let last = performance.now(), acc = 0;
  function tick(now) {
    const dt = Math.min(0.25, Math.max(0, (now - last) / 1000));
    last = now;
    if (playing) {
      acc += dt * fps;
      const n = Math.floor(acc);
      if (n > 0) { acc -= n; setFrame((frame + n) % T); }
    } else {
      acc = 0;
    }
    if (dirty) draw();
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
} catch (e) {
  fail(e);
}
})();
)JS";

}  // namespace

std::filesystem::path default_npm_dir() {
  if (const char* d = std::getenv("TEACH_NPM_DIR"); d && *d) return d;
  std::filesystem::path cache;
  if (const char* c = std::getenv("TEACH_CACHE"); c && *c)
    cache = c;
  else if (const char* h = std::getenv("HOME"); h && *h)
    cache = std::filesystem::path(h) / ".cache" / "teach";
  else
    cache = std::filesystem::path(".cache") / "teach";
  return cache / "npm";
}

std::filesystem::path three_module_path(const std::filesystem::path& npm_dir) {
  const auto build = npm_dir / "node_modules" / "three" / "build";
  for (const char* f : {"three.module.min.js", "three.module.js"})
    if (std::filesystem::is_regular_file(build / f)) return build / f;
  throw Error("three.js not found: no three.module.min.js in " + build.string() +
              " (run scripts/setup.sh, or set TEACH_NPM_DIR to the folder holding node_modules/three)");
}

std::string html_viewer(const MotionResult& m, const std::filesystem::path& npm_dir) {
  validate(m);
  const auto three_path = three_module_path(npm_dir);
  const std::string three = three_as_classic_script(read_all(three_path), three_path);

  std::string title;
  for (const auto& t : m.texts) title += (title.empty() ? "" : ", then ") + t;
  if (title.empty()) title = "motion";

  std::string h;
  h.reserve(three.size() + m.joints.size() * 8 + 32768);
  h += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width,initial-scale=1\">\n";
  h += "<meta name=\"generator\" content=\"teach " TEACH_VERSION "\">\n";
  h += "<title>teach: " + html_escape(title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  // First, so that it also reports errors of the scripts below (a console line of its own).
  h += "<script>window.addEventListener(\"error\", function (e) { console.error(\"teach-viewer: error \" + e.message); "
       "});</script>\n";
  h += "<div id=\"view\"></div>\n";
  h += "<div id=\"brand\"><b>teach</b> &middot; " + std::to_string(m.frames) + " frames &middot; ";
  {
    char fps[32];
    auto r = std::to_chars(fps, fps + sizeof fps, m.fps);
    h.append(fps, r.ptr);
  }
  h += " fps</div>\n";
  h += "<div id=\"caption\"><span class=\"step\"></span><span class=\"text\"></span></div>\n";
  h += "<div id=\"error\"></div>\n";
  h += "<div id=\"panel\">\n<div class=\"row\"><button id=\"play\" type=\"button\"></button>"
       "<div id=\"track\"><input id=\"scrub\" type=\"range\" min=\"0\" max=\"0\" step=\"1\" value=\"0\" "
       "aria-label=\"frame\"></div><span id=\"time\"></span></div>\n"
       "<div id=\"timeline\"></div>\n"
       "<div id=\"hint\">drag to rotate &middot; wheel to zoom &middot; space: play/pause &middot; "
       "&larr;/&rarr;: step &middot; click a prompt to jump to it</div>\n</div>\n";
  h += "<script type=\"application/json\" id=\"teach-motion\">" + motion_json(m) + "</script>\n";
  std::string version = "?";
  try {
    version =
        nlohmann::json::parse(read_all(three_path.parent_path().parent_path() / "package.json")).value("version", "?");
  } catch (const std::exception&) {  // the version only names the build in a comment
  }
  h += "<script>\n/* three.js " + version + " (npm three, build/" + three_path.filename().string() +
       "), inlined by teach; its license header follows */\n";
  h += three;
  h += "</script>\n<script>";
  h += kViewer;
  h += "</script>\n</body>\n</html>\n";
  return h;
}

void write_html_viewer(const std::filesystem::path& path, const MotionResult& m) {
  write_file_atomic(path, html_viewer(m));
}

}  // namespace teach::io
