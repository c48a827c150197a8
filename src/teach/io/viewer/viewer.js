// The HTML viewer's code (teach/io/html_viewer.cpp inlines it after three.js and the motion's
// JSON in <script id="teach-motion">); embedded into the library at build time.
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
