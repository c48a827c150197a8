// Headless Chromium for the browser tests and benchmarks: Debian's chromium driven by the pinned
// puppeteer-core (scripts/setup_npm.sh), with the flags that work as root on a machine without a
// GPU (../shared/docs/CLIENTS.md: WebGL on SwiftShader), in a fresh profile removed by close().
//   const { browser, close } = await launchChromium({ width: 1280, height: 800 });
import { createRequire } from "node:module";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";

export const npmDir = process.env.TEACH_NPM_DIR ||
                      path.join(process.env.TEACH_CACHE || path.join(os.homedir(), ".cache/teach"), "npm");

export async function launchChromium({ width = 1280, height = 800 } = {}) {
  const puppeteer = createRequire(path.join(npmDir, "package.json"))("puppeteer-core");
  const userData = fs.mkdtempSync(path.join(os.tmpdir(), "teach-chromium-"));
  const browser = await puppeteer.launch({
    executablePath: "/usr/bin/chromium",
    headless: true,
    userDataDir: userData,
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage", "--enable-unsafe-swiftshader",
           `--window-size=${width},${height}`],
    defaultViewport: { width, height },
    protocolTimeout: 120000,
  });
  const close = async () => {
    await browser.close();
    fs.rmSync(userData, { recursive: true, force: true });
  };
  return { browser, close };
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Polls f() until it returns something truthy (returned), or calls fail(message) after ms.
export async function until(what, f, fail, ms = 60000) {
  const t0 = Date.now();
  for (;;) {
    const v = await f();
    if (v) return v;
    if (Date.now() - t0 > ms) fail(`timed out waiting for ${what}`);
    await sleep(100);
  }
}

// The HTML viewer's player in `frame`: look() reads its frame number, caption and canvas
// pixels; at(f) scrubs to frame f, waits for the redraw and looks.
export function viewerPlayer(frame) {
  const look = () => frame.evaluate(() => ({
    frame: Number(document.getElementById("scrub").value),
    caption: document.querySelector("#caption .text").textContent,
    pixels: document.querySelector("#view canvas").toDataURL("image/png"),
  }));
  const at = async (f) => {
    await frame.evaluate((v) => {
      const s = document.getElementById("scrub");
      s.value = String(v);
      s.dispatchEvent(new Event("input"));
    }, f);
    await sleep(300);
    return look();
  };
  return { look, at };
}
