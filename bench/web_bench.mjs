// bench/web_bench.sh's measurements of the static site (teach web-export) and teach.wasm.
//   node web_bench.mjs node SITE_DIR RUNS [KERNELS]   -> {"load_ms", "generate_ms", "generate_text_ms", "kernels"}
//   node web_bench.mjs chromium PORT RUNS LOADS       -> {"cold_load_ms", "warm_load_ms", "transfer_bytes",
//                                                        "generate_ms", "generate_page_ms", "generate_text_ms", "kernels"}
// generate_ms: the texts' encodings cached (as after a first generation); generate_text_ms: with
// the text encoder run too (the cache cleared first). Times are medians.
// The sequence is the README's: walk 3 s, punch/strike 2 s, walk 3 s, seed 0.
import { createRequire } from "node:module";
import path from "node:path";
import { launchChromium } from "../tests/support/chromium.mjs";

const ACTIONS = [{ text: "walk", seconds: 3 }, { text: "punch/strike", seconds: 2 }, { text: "walk", seconds: 3 }];
const median = (xs) => { const s = xs.slice().sort((a, b) => a - b); const n = s.length; return n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2; };
const [mode, ...args] = process.argv.slice(2);

if (mode === "node") {
  const [site, runs, kernels] = args;
  const require = createRequire(import.meta.url);
  const teach = require(path.resolve(site, "teach.js"));
  const t0 = performance.now();
  const model = await teach.load({ base: path.join(site, "weights") + "/", wasm: path.join(site, "teach.wasm") },
                                 kernels ? { kernels: kernels } : {});
  const load = performance.now() - t0;
  model.generate(ACTIONS, { seed: 0 });  // warm-up
  const ms = [], fresh = [];
  for (let i = 0; i < Number(runs); ++i) {
    let t = performance.now();
    model.generate(ACTIONS, { seed: 0 });
    ms.push(performance.now() - t);
    model.clearTextCache();
    t = performance.now();
    model.generate(ACTIONS, { seed: 0 });
    fresh.push(performance.now() - t);
  }
  console.log(JSON.stringify({ load_ms: load, generate_ms: median(ms), generate_text_ms: median(fresh),
                               kernels: model.info.kernels }));
} else if (mode === "chromium") {
  const [port, runs, loads] = args;
  const { browser, close } = await launchChromium();
  const url = `http://127.0.0.1:${port}/`;
  // One load: navigation to "teach-app: model loaded"; the bytes received over the network.
  async function load(page) {
    const cdp = await page.createCDPSession();
    await cdp.send("Network.enable");
    let bytes = 0;
    cdp.on("Network.loadingFinished", (e) => { bytes += e.encodedDataLength; });
    const loaded = new Promise((resolve) => page.on("console", (m) => { if (m.text().startsWith("teach-app: model loaded")) resolve(); }));
    const t0 = Date.now();
    await page.goto(url, { waitUntil: "load" });
    await loaded;
    const ms = Date.now() - t0;
    await cdp.detach();
    return { ms, bytes };
  }
  try {
    const cold = [], warm = [];
    let transfer = 0, page = null;
    for (let i = 0; i < Number(loads); ++i) {
      const ctx = await browser.createBrowserContext();  // an empty cache each time
      page = await ctx.newPage();
      const c = await load(page);
      cold.push(c.ms);
      transfer = c.bytes;
      const w = await load(page);  // the same context again: the Cache API and the HTTP cache
      warm.push(w.ms);
      if (i + 1 < Number(loads)) await ctx.close();
    }
    const timed = await page.evaluate((actions, n) => {
      const m = window.teachApp.model, gen = [], withPage = [], fresh = [];
      m.generate(actions, { seed: 0 });
      for (let i = 0; i < n; ++i) {
        let t = performance.now();
        m.generate(actions, { seed: 0 });
        gen.push(performance.now() - t);
        m.clearTextCache();
        t = performance.now();
        m.generate(actions, { seed: 0 });
        fresh.push(performance.now() - t);
        t = performance.now();
        m.generate(actions, { seed: 0 });
        m.file("html");
        withPage.push(performance.now() - t);
      }
      return { gen, withPage, fresh, kernels: m.info.kernels };
    }, ACTIONS, Number(runs));
    console.log(JSON.stringify({ cold_load_ms: median(cold), warm_load_ms: median(warm), transfer_bytes: transfer,
                                 generate_ms: median(timed.gen), generate_page_ms: median(timed.withPage),
                                 generate_text_ms: median(timed.fresh),
                                 kernels: timed.kernels, loads: Number(loads) }));
  } finally {
    await close();
  }
} else {
  console.error("usage: web_bench.mjs node SITE RUNS [KERNELS] | chromium PORT RUNS LOADS");
  process.exit(2);
}
