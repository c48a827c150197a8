// ctest web.browser: the static site of teach web-export in a real browser (Debian's chromium,
// the pinned puppeteer-core), served from a loopback static server. Waits for the model to load
// (progress bar), types two actions, clicks Generate, checks that the player's canvas changes
// between two play times (and that the prompt label follows), that the joints the page exposes
// (window.teachApp.motion) equal the native ones, that every request stayed on the server, saves
// a screenshot and downloads the BVH, GLB and npz. Prints one JSON line of what it saw.
// Usage: node browser_test.mjs PORT SCREENSHOT.png DOWNLOAD_DIR NATIVE.json TOL
import fs from "node:fs";
import path from "node:path";
import { launchChromium, sleep, until as poll, viewerPlayer } from "../support/chromium.mjs";

const [port, shot, downloads, nativeFile, tolText] = process.argv.slice(2);
const tol = Number(tolText);
const native = JSON.parse(fs.readFileSync(nativeFile, "utf8")).motions[0];

function fail(msg) {
  process.stderr.write(`web browser_test: ${msg}\n`);
  process.exit(1);
}
const until = (what, f, ms) => poll(what, f, fail, ms);

const origin = `http://127.0.0.1:${port}`;
const { browser, close } = await launchChromium({ width: 1280, height: 800 });
const seen = { console: [], requests: [] };
try {
  const page = await browser.newPage();
  page.on("console", (m) => seen.console.push(m.text()));
  page.on("pageerror", (e) => seen.console.push("pageerror " + e.message));
  page.on("request", (r) => seen.requests.push(r.url()));
  const cdp = await page.createCDPSession();
  await cdp.send("Browser.setDownloadBehavior", { behavior: "allow", downloadPath: downloads });
  const t0 = Date.now();
  await page.goto(origin + "/", { waitUntil: "load", timeout: 60000 });
  await until("the app", () => seen.console.includes("teach-app: ready"));
  // The app is ready before the weights are: the progress bar is up (it goes when they are in).
  seen.progressBar = await page.evaluate(() => {
    const bar = document.getElementById("loading");
    return bar ? { value: bar.value, max: bar.max } : (window.teachApp.model ? "already loaded" : null);
  });
  if (!seen.progressBar) fail("no progress bar while the weights load");
  await until("the model", () => seen.console.some((l) => l.startsWith("teach-app: model loaded")));
  seen.loadMs = Date.now() - t0;
  seen.kernels = await page.evaluate(() => window.teachApp.model.info.kernels);
  if (await page.evaluate(() => !!document.getElementById("loading"))) fail("the progress bar stayed after loading");

  // Two actions, typed (the defaults are walk 3 s and dance 2 s). Leaving a field rebuilds the
  // blocks, and so does a text's report when it arrives, which under load can detach the next
  // field between finding and typing into it: type again until the block holds the text.
  for (const [i, text] of [[0, "jump"], [1, "walk"]]) {
    const field = `.block[data-index="${i}"] input.text`;
    for (let tries = 0; ; ++tries) {
      if (tries === 20) fail(`block ${i} did not take the text "${text}" in 20 tries`);
      try {
        const input = await page.$(field);
        await input.click({ clickCount: 3 });
        await input.type(text);
        await page.keyboard.press("Tab");
      } catch {
        // detached by a rebuild: the check below fails and it is typed again
      }
      await sleep(400);
      if ((await page.$eval(field, (el) => el.value).catch(() => "")) === text) break;
    }
  }
  seen.blocks = await page.$$eval(".block", (bs) => bs.map((b) => b.querySelector("input.text").value + " " +
                                                              b.querySelector(".seconds").textContent));
  if (seen.blocks.join() !== "jump 3.0 s,walk 2.0 s") fail("the timeline holds " + JSON.stringify(seen.blocks));
  seen.verdicts = await page.$$eval(".block .verdict", (vs) => vs.map((v) => v.textContent));

  await page.click("#generate");
  await until("the motion", () => seen.console.some((l) => l.startsWith("teach-app: generated")));
  await until("the player", () => seen.console.some((l) => l.startsWith("teach-viewer: ready")));
  seen.status = await page.$eval("#status", (e) => e.textContent);
  const frame = await until("the player frame", async () => {
    const f = page.frames().find((fr) => fr !== page.mainFrame());
    return f && (await f.$("#scrub")) ? f : null;
  });
  const { at } = viewerPlayer(frame);
  const a = await at(30), b = await at(120);
  seen.scrub = { 30: a.caption, 120: b.caption, canvasChanged: a.pixels !== b.pixels };
  if (a.caption !== "jump" || b.caption !== "walk" || a.pixels === b.pixels) fail("playing: " + JSON.stringify(seen.scrub));

  // The joints the page generated against the native core's.
  const joints = await page.evaluate(() => Array.from(window.teachApp.motion.joints));
  if (joints.length !== native.joints.length) fail(`the page has ${joints.length / 66} frames, native ${native.frames}`);
  let d = 0;
  for (let k = 0; k < joints.length; ++k) d = Math.max(d, Math.abs(joints[k] - native.joints[k]));
  seen.frames = joints.length / 66;
  seen.maxJointError = d;
  if (!(d <= tol)) fail(`joints differ from native by ${d} m (bound ${tol})`);
  await at(45);
  await page.screenshot({ path: shot });

  // The downloads, made in the page: the BVH (read back by browser_test.sh), the GLB and the npz
  // (their magic bytes here; web.node checks their content).
  seen.downloads = {};
  for (const [format, magic] of [["bvh", "HIERARCHY"], ["glb", "glTF"], ["npz", "PK\x03\x04"]]) {
    await page.click(`.downloads button[data-format="${format}"]`);
    const file = path.join(downloads, "teach." + format);
    await until("the " + format + " download", () => fs.existsSync(file) &&
                !fs.readdirSync(downloads).some((n) => n.endsWith(".crdownload")));
    const bytes = fs.readFileSync(file);
    if (bytes.subarray(0, magic.length).toString("latin1") !== magic) fail(`the ${format} download starts with ${JSON.stringify(bytes.subarray(0, 9).toString("latin1"))}`);
    seen.downloads[format] = bytes.length;
  }

  const foreign = seen.requests.filter((u) => !u.startsWith(origin + "/") && !/^(data|blob|about):/.test(u));
  if (foreign.length) fail("requests outside the site: " + JSON.stringify(foreign));
  seen.requests = seen.requests.map((u) => u.slice(origin.length));
  const errors = seen.console.filter((l) => / error /.test(" " + l + " ") || l.startsWith("pageerror"));
  if (errors.length) fail("console errors: " + JSON.stringify(errors));
} finally {
  await close();
}
delete seen.console;
console.log(JSON.stringify(seen));
