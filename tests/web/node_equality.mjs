// ctest web.node: teach.wasm under node against the native core. Loads an exported site's
// teach.js and weights, generates the 10 prompt sequences of sequences.json and compares the
// joints with the native ones (web_reference's JSON), and compares the token ids of the 41
// sentences of the native text tests (tests/ref/use_sentences.json): the page normalises with
// String.prototype.normalize("NFKC"), the native tokenizer with ICU. Prints one line per
// sequence and a summary; exits 1 when a joint differs by more than TOL metres or a token differs.
// With OUT_DIR it also writes the first sequence's downloads as the page makes them (seq0.bvh,
// seq0.glb, seq0.npz) for node_test.sh to check with numpy and the glTF validator.
// Usage: node node_equality.mjs SITE_DIR REFERENCE.json TOL SOURCE_DIR [OUT_DIR]
import { createRequire } from "node:module";
import fs from "node:fs";
import path from "node:path";

const [site, refFile, tolText, src, out] = process.argv.slice(2);
const tol = Number(tolText);
const require = createRequire(import.meta.url);
const teach = require(path.resolve(site, "teach.js"));
const input = JSON.parse(fs.readFileSync(path.join(src, "tests/web/sequences.json"), "utf8"));
const sentences = JSON.parse(fs.readFileSync(path.join(src, "tests/ref/use_sentences.json"), "utf8"));
const ref = JSON.parse(fs.readFileSync(refFile, "utf8"));
const precision = JSON.parse(fs.readFileSync(path.join(site, "weights/manifest.json"), "utf8")).precision;

const model = await teach.load({ base: path.join(site, "weights") + "/", wasm: path.join(site, "teach.wasm") });
let worst = 0, failed = false;
input.sequences.forEach((s, i) => {
  const m = model.generate(s.actions, { seed: s.seed });
  const r = ref.motions[i];
  if (m.frames !== r.frames) {
    if (i === 0 && out) for (const f of ["bvh", "glb", "npz"]) fs.writeFileSync(path.join(out, "seq0." + f), model.file(f));
  console.log(`sequence ${i}: ${m.frames} frames, native ${r.frames}`);
    failed = true;
    return;
  }
  let d = 0;
  for (let k = 0; k < r.joints.length; ++k) d = Math.max(d, Math.abs(m.joints[k] - r.joints[k]));
  worst = Math.max(worst, d);
  if (!(d <= tol)) failed = true;
  if (i === 0 && out) for (const f of ["bvh", "glb", "npz"]) fs.writeFileSync(path.join(out, "seq0." + f), model.file(f));
  console.log(`sequence ${i}: ${m.frames} frames, ${s.actions.map((a) => a.text).join(" | ")}: max |joint - native| = ${d.toExponential(2)} m`);
});
let same = 0;
sentences.forEach((t, i) => {
  const ids = model.tokens(t);
  if (JSON.stringify(ids) === JSON.stringify(ref.tokens[i])) ++same;
  else { failed = true; console.log(`tokens differ for ${JSON.stringify(t)}: ${JSON.stringify(ids)} vs ${JSON.stringify(ref.tokens[i])}`); }
});
console.log(`web node (${precision} weights, kernels ${model.info.kernels}): ${input.sequences.length} sequences, ` +
            `max joint error ${worst.toExponential(2)} m (bound ${tol}); tokens equal on ${same}/${sentences.length} sentences`);
if (failed) process.exit(1);
console.log("web node: ok");
