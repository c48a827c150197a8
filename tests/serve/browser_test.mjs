// The web app of teach serve in a real browser: Debian's chromium driven by the pinned
// puppeteer-core (scripts/setup_npm.sh). Loads the app, types two actions, drags the first one's
// right edge by one second, generates with Ctrl+Enter, checks that the player's canvas changes
// while it plays and between two scrubbed times and that the prompt label follows the playhead,
// saves a screenshot, downloads the BVH, reorders the blocks by dragging and opens the page's link
// in a new tab (the same state). Prints one JSON line of what it saw.
// Usage: node browser_test.mjs PORT SCREENSHOT.png DOWNLOAD_DIR
import fs from "node:fs";
import path from "node:path";
import { launchChromium, sleep, until as poll, viewerPlayer } from "../support/chromium.mjs";

const [port, shot, downloads] = process.argv.slice(2);

function fail(msg) {
  process.stderr.write(`browser_test: ${msg}\n`);
  process.exit(1);
}
const until = (what, f, ms = 20000) => poll(what, f, fail, ms);

const { browser, close } = await launchChromium({ width: 1280, height: 800 });
const seen = { console: [] };
try {
  const page = await browser.newPage();
  page.on("console", (m) => seen.console.push(m.text()));
  page.on("pageerror", (e) => seen.console.push("pageerror " + e.message));
  const cdp = await page.createCDPSession();
  await cdp.send("Browser.setDownloadBehavior", { behavior: "allow", downloadPath: downloads });
  await page.goto(`http://127.0.0.1:${port}/`, { waitUntil: "load", timeout: 30000 });
  await until("the app", () => seen.console.includes("teach-app: ready"));

  // Two actions, typed. The blocks are rebuilt when the prompt reports arrive (after a pause in
  // typing): each field is taken once the page is quiet.
  const quiet = () => page.waitForNetworkIdle({ idleTime: 400, timeout: 20000 });
  await quiet();
  for (const [i, text] of [[0, "walk"], [1, "dance"]]) {
    const input = await page.$(`.block[data-index="${i}"] input.text`);
    await input.click({ clickCount: 3 });
    await input.type(text);
    await page.keyboard.press("Tab");
    await quiet();
  }
  // Drag the first block's right edge by 90 px = 1 s (snapped to 0.1 s).
  const edge = await (await page.$('.block[data-index="0"] .edge')).boundingBox();
  const x = edge.x + edge.width / 2, y = edge.y + edge.height / 2;
  await page.mouse.move(x, y);
  await page.mouse.down();
  for (let k = 1; k <= 10; ++k) await page.mouse.move(x + 9 * k, y);
  await page.mouse.up();
  seen.seconds = await page.$$eval(".block .seconds", (s) => s.map((e) => e.textContent));
  if (seen.seconds[0] !== "4.0 s" || seen.seconds[1] !== "2.0 s") fail("the drag gave " + JSON.stringify(seen.seconds));
  seen.fragment = decodeURIComponent(await page.evaluate(() => window.location.hash));

  // Generate with Ctrl+Enter; the player (the HTML viewer) loads in the iframe.
  await page.keyboard.down("Control");
  await page.keyboard.press("Enter");
  await page.keyboard.up("Control");
  await until("the motion", () => seen.console.some((l) => l.startsWith("teach-app: generated")));
  await until("the player", () => seen.console.some((l) => l.startsWith("teach-viewer: ready")));
  const frame = await until("the player frame", async () => {
    const f = page.frames().find((fr) => fr !== page.mainFrame());
    return f && (await f.$("#scrub")) ? f : null;
  });
  const { look, at } = viewerPlayer(frame);
  const first = await look();
  await sleep(1500);  // it plays
  const later = await look();
  seen.playing = { from: first.frame, to: later.frame, canvasChanged: first.pixels !== later.pixels };
  if (!(later.frame > first.frame) || first.pixels === later.pixels) fail("the player did not play: " + JSON.stringify(seen.playing));
  const a = await at(30), b = await at(150);
  seen.scrub = { 30: a.caption, 150: b.caption, canvasChanged: a.pixels !== b.pixels };
  if (a.caption !== "walk" || b.caption !== "dance" || a.pixels === b.pixels) fail("scrubbing: " + JSON.stringify(seen.scrub));
  await at(60);
  await page.screenshot({ path: shot });

  // The BVH download.
  await page.click('.downloads button[data-format="bvh"]');
  const file = path.join(downloads, "teach.bvh");
  await until("the download", () => fs.existsSync(file) && !fs.readdirSync(downloads).some((n) => n.endsWith(".crdownload")));
  seen.download = { file, bytes: fs.statSync(file).size };
  // Reorder: drag the second block's grip to the far left; then the link reproduces the state.
  const grip = await (await page.$('.block[data-index="1"] .grip')).boundingBox();
  await page.mouse.move(grip.x + grip.width / 2, grip.y + grip.height / 2);
  await page.mouse.down();
  for (let k = 1; k <= 10; ++k) await page.mouse.move(grip.x + grip.width / 2 - 40 * k, grip.y + grip.height / 2);
  await page.mouse.up();
  const texts = () => page.$$eval(".block input.text", (s) => s.map((e) => e.value));
  seen.reordered = await texts();
  if (seen.reordered.join() !== "dance,walk") fail("reordering gave " + JSON.stringify(seen.reordered));
  const link = page.url();
  const again = await browser.newPage();
  await again.goto(link, { waitUntil: "load", timeout: 30000 });
  seen.fromLink = await again.$$eval(".block", (bs) => bs.map((b) => b.querySelector("input.text").value + " " +
                                                                     b.querySelector(".seconds").textContent));
  if (seen.fromLink.join() !== "dance 2.0 s,walk 4.0 s") fail("the link gave " + JSON.stringify(seen.fromLink));
  const errors = seen.console.filter((l) => / error /.test(" " + l + " ") || l.startsWith("pageerror"));
  if (errors.length) fail("console errors: " + JSON.stringify(errors));
} finally {
  await close();
}
delete seen.console;
console.log(JSON.stringify(seen));
