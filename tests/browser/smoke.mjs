// Browser smoke test: opens the built web app in headless Chromium (WebGL2 through
// SwiftShader), runs Example 1's check, synthesis and a short Monte-Carlo through the real
// Web Worker (#preset=example1&run=all), and asserts on what the page reports and on a
// screenshot that is not blank.
//
//   node tests/browser/smoke.mjs URL SCREENSHOT.png
import { chromium } from "playwright-core";
import { readFileSync } from "node:fs";
import { PNG } from "pngjs";

const url = process.argv[2] ?? "http://127.0.0.1:8765/#preset=example1&run=all";
const shot = process.argv[3] ?? "smoke.png";
const fail = (msg) => { console.error(`SMOKE FAILED: ${msg}`); process.exit(1); };

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run", "--disable-quic"],
});
const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
const lines = [];
page.on("console", (m) => { lines.push(m.text()); console.log(`[page] ${m.text()}`); });
page.on("pageerror", (e) => { lines.push(`pageerror ${e.message}`); console.log(`[pageerror] ${e.message}`); });

const t0 = Date.now();
await page.goto(url);
try {
  await page.waitForFunction(() => document.body.dataset.sporadicFirstFrame, null, { timeout: 120_000 });
} catch { fail("no first frame within 120 s"); }
const firstFrameMs = Date.now() - t0;
let result;
try {
  await page.waitForFunction(() => document.body.dataset.sporadicSmoke, null, { timeout: 900_000 });
  result = await page.evaluate(() => document.body.dataset.sporadicSmoke);
} catch { fail("the app reported no outcome within 15 min"); }
await page.waitForTimeout(2000); // let the plots draw
await page.screenshot({ path: shot });
await browser.close();

console.log(`first frame after ${firstFrameMs} ms; outcome: ${result}`);
const ready = lines.findIndex((l) => l.includes("worker ready"));
const outcome = lines.findIndex((l) => l.includes("SPORADIC smoke"));
if (ready < 0) fail("the worker never said it was ready");
if (outcome >= 0 && ready > outcome) fail("work finished before the worker said ready");
if (!result.startsWith("ok:")) fail(result);
if (!result.includes("feasible=true")) fail(`synthesis not feasible: ${result}`);

// Not blank: many distinct colours and a fair share of non-background pixels.
const png = PNG.sync.read(readFileSync(shot));
const colours = new Set();
let differing = 0;
const bg = [png.data[0], png.data[1], png.data[2]];
for (let i = 0; i < png.data.length; i += 4 * 7) {
  const c = (png.data[i] << 16) | (png.data[i + 1] << 8) | png.data[i + 2];
  colours.add(c);
  if (Math.abs(png.data[i] - bg[0]) + Math.abs(png.data[i + 1] - bg[1]) + Math.abs(png.data[i + 2] - bg[2]) > 30) differing++;
}
const share = differing / (png.data.length / (4 * 7));
console.log(`screenshot ${png.width}×${png.height}: ${colours.size} colours, ${(100 * share).toFixed(1)} % non-background`);
if (colours.size < 50 || share < 0.05) fail("the screenshot looks blank");
console.log("SMOKE OK");
