// Browser test: the built web app in headless Chromium (WebGL2 through SwiftShader), served
// from a sub-path, used the way a lecture uses it.
//
//   node tests/browser/smoke.mjs BASE_URL OUTDIR
//
// BASE_URL is where dist/ is served, e.g. http://127.0.0.1:8765/sporadic/ (a sub-path, as on
// a project page). The test
//  1. opens it with no fragment at 1280×720: the page is light before the wasm starts, and
//     Example 1 is checked, designed and simulated by itself through the real Web Worker;
//  2. checks, from the rectangles the app reports (data-sporadic-layout), that every panel
//     and plot lies inside the viewport or inside a scroll area that does, and that nothing
//     is cut off at the sides; that 60 mouse moves over the editor change no rectangle; that
//     the wheel over a plot scrolls the page;
//  3. repeats the layout check on a 390×844 phone at devicePixelRatio 2, where the canvas
//     must have 2 pixels per CSS pixel (not a blurry upscale);
//  4. runs #preset=example1&run=all and checks the reported outcome (feasible synthesis);
//  5. follows the first three steps of the built-in tour (#lesson=tour), paging with
//     PageDown as a presenter's remote does, each step complete with its numbers;
//  6. runs Example 1's λ(γ) curve (the K key) on one Web Worker and on a pool of two, and
//     checks that the two answers are the same bytes;
// and takes a screenshot at each size, checked not to be blank.
import { chromium } from "playwright-core";
import { readFileSync } from "node:fs";
import { PNG } from "pngjs";
import { curveRun, monteCarloRun } from "./curve.mjs";

const base = process.argv[2] ?? "http://127.0.0.1:8765/sporadic/";
const out = process.argv[3] ?? "target/browser";
const fail = (msg) => { console.error(`BROWSER TEST FAILED: ${msg}`); process.exit(1); };
const ok = (msg) => console.log(`ok  ${msg}`);

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run", "--disable-quic"],
});

async function open(width, height, dpr, url) {
  const context = await browser.newContext({ viewport: { width, height }, deviceScaleFactor: dpr });
  const page = await context.newPage();
  const lines = [];
  page.on("console", (m) => { lines.push(m.text()); if (!m.text().includes("layout")) console.log(`[page] ${m.text()}`); });
  page.on("pageerror", (e) => { lines.push(`pageerror ${e.message}`); console.log(`[pageerror] ${e.message}`); });
  page.on("response", (r) => { if (r.status() >= 400) lines.push(`HTTP ${r.status()} ${r.url()}`); });
  await page.goto(url);
  return { context, page, lines };
}

const attr = (page, key) => page.evaluate((k) => document.body.dataset[k], key);
const layout = async (page) => JSON.parse((await attr(page, "sporadicLayout")) ?? "null");

async function waitFor(page, what, predicate, arg, timeout = 600_000) {
  try {
    await page.waitForFunction(predicate, arg, { timeout, polling: 200 });
  } catch {
    fail(`${what} did not happen within ${timeout / 1000} s`);
  }
}

/// Every item inside the viewport, or in a scroll area inside the viewport; nothing cut at
/// the sides; no two plots overlapping.
function checkLayout(report, label) {
  if (!report) fail(`${label}: the app reported no layout`);
  const [vx0, vy0, vx1, vy1] = report.viewport;
  const eps = 1.5;
  const inside = (r, c) => r[0] >= c[0] - eps && r[1] >= c[1] - eps && r[2] <= c[2] + eps && r[3] <= c[3] + eps;
  for (const item of report.items) {
    const { name, rect, clip, scrolled } = item;
    if (!inside(clip, report.viewport)) fail(`${label}: ${name}'s visible area ${clip} leaves the viewport ${report.viewport}`);
    if (rect[0] < clip[0] - eps || rect[2] > clip[2] + eps) fail(`${label}: ${name} ${rect} is cut off at the side of ${clip}`);
    if (!scrolled && !inside(rect, report.viewport)) fail(`${label}: ${name} ${rect} lies outside the viewport`);
    if (rect[2] - rect[0] < 40 || rect[3] - rect[1] < 20) fail(`${label}: ${name} ${rect} is squeezed`);
  }
  const plots = report.items.filter((i) => i.name.startsWith("plot:"));
  for (let i = 0; i < plots.length; i++) {
    for (let j = i + 1; j < plots.length; j++) {
      const a = plots[i].rect, b = plots[j].rect;
      const overlap = Math.min(a[2], b[2]) - Math.max(a[0], b[0]) > eps && Math.min(a[3], b[3]) - Math.max(a[1], b[1]) > eps;
      if (overlap) fail(`${label}: ${plots[i].name} ${a} overlaps ${plots[j].name} ${b}`);
    }
  }
  ok(`${label}: ${report.items.length} rectangles inside ${vx1 - vx0}×${vy1 - vy0} (plots: ${plots.map((p) => p.name).join(", ")})`);
}

function notBlank(file, label) {
  const png = PNG.sync.read(readFileSync(file));
  const colours = new Set();
  let differing = 0;
  const bg = [png.data[0], png.data[1], png.data[2]];
  for (let i = 0; i < png.data.length; i += 4 * 7) {
    colours.add((png.data[i] << 16) | (png.data[i + 1] << 8) | png.data[i + 2]);
    if (Math.abs(png.data[i] - bg[0]) + Math.abs(png.data[i + 1] - bg[1]) + Math.abs(png.data[i + 2] - bg[2]) > 30) differing++;
  }
  const share = differing / (png.data.length / (4 * 7));
  if (colours.size < 50 || share < 0.05) fail(`${label}: the screenshot looks blank (${colours.size} colours, ${(100 * share).toFixed(1)} %)`);
  ok(`${label}: screenshot ${png.width}×${png.height}, ${colours.size} colours, ${(100 * share).toFixed(1)} % non-background`);
}

// 1. A first visit at 1280×720, from the sub-path, no fragment.
{
  const t0 = Date.now();
  const { context, page, lines } = await open(1280, 720, 1, base);
  const bg = await page.evaluate(() => getComputedStyle(document.body).backgroundColor);
  if (bg !== "rgb(248, 248, 248)") fail(`the page background before the app starts is ${bg}, not light`);
  ok(`light page before the wasm starts (${bg})`);
  await waitFor(page, "a computed Monte-Carlo on arrival",
    () => (document.body.dataset.sporadicLastJob ?? "").startsWith("Monte-Carlo"));
  ok(`Example 1 checked, designed and simulated ${((Date.now() - t0) / 1000).toFixed(1)} s after opening: ${await attr(page, "sporadicLastJob")}`);
  if (!lines.some((l) => l.includes("worker ready"))) fail("the worker never said it was ready");
  if (lines.some((l) => l.startsWith("HTTP 4"))) fail(`a request failed: ${lines.filter((l) => l.startsWith("HTTP"))}`);
  await page.waitForTimeout(1500);
  // Close the welcome card (Escape is not bound to it: click its Close button by layout).
  const first = await layout(page);
  checkLayout(first, "1280×720");
  if (!first.items.some((i) => i.name === "plot:e_p")) fail("no e_p plot on arrival");
  await page.screenshot({ path: `${out}/1280x720.png` });
  notBlank(`${out}/1280x720.png`, "1280×720");

  const editor = first.items.find((i) => i.name === "panel:editor").rect;
  const before = JSON.stringify(await layout(page));
  for (let k = 0; k < 60; k++) {
    await page.mouse.move(editor[0] + 20 + ((k * 37) % (editor[2] - editor[0] - 40)), editor[1] + 40 + ((k * 53) % (editor[3] - editor[1] - 80)));
    await page.waitForTimeout(30);
  }
  await page.mouse.move(1270, 710);
  await page.waitForTimeout(500);
  const after = JSON.stringify(await layout(page));
  if (before !== after) fail(`moving the mouse over the editor changed the layout:\n${before}\n${after}`);
  ok("60 mouse moves over the editor: no rectangle changed");

  const plot = first.items.find((i) => i.name === "plot:e_p").rect;
  await page.mouse.move((plot[0] + plot[2]) / 2, (plot[1] + plot[3]) / 2);
  await page.mouse.wheel(0, 300);
  await page.waitForTimeout(800);
  const scrolled = (await layout(page)).items.find((i) => i.name === "plot:e_p");
  if (!scrolled || scrolled.rect[1] > plot[1] - 50) fail(`the wheel over a plot did not scroll the page: ${plot} → ${scrolled?.rect}`);
  ok(`the wheel over a plot scrolls the page (plot top ${plot[1]} → ${scrolled.rect[1]})`);
  await context.close();
}

// 2. 1920×1080 (a projector).
{
  const { context, page } = await open(1920, 1080, 1, base);
  await waitFor(page, "a computed Monte-Carlo", () => (document.body.dataset.sporadicLastJob ?? "").startsWith("Monte-Carlo"));
  await page.waitForTimeout(1500);
  checkLayout(await layout(page), "1920×1080");
  await context.close();
}

// 3. A phone.
{
  const { context, page } = await open(390, 844, 2, base);
  await waitFor(page, "a computed Monte-Carlo on a phone", () => (document.body.dataset.sporadicLastJob ?? "").startsWith("Monte-Carlo"));
  await page.waitForTimeout(1500);
  const report = await layout(page);
  checkLayout(report, "390×844");
  if (report.items.some((i) => i.name === "panel:editor")) fail("a side panel on a phone");
  const [cw, css] = await page.evaluate(() => [document.querySelector("canvas").width, document.querySelector("canvas").getBoundingClientRect().width]);
  if (Math.abs(cw - 2 * css) > 2) fail(`the canvas has ${cw} pixels for ${css} CSS pixels at devicePixelRatio 2 (blurry)`);
  ok(`canvas ${cw} px for ${css} CSS px at devicePixelRatio 2`);
  await page.screenshot({ path: `${out}/390x844.png` });
  notBlank(`${out}/390x844.png`, "390×844");
  await context.close();
}

// 4. Run all from a link, through the worker.
{
  const { context, page, lines } = await open(1400, 900, 1, `${base}#preset=example1&run=all`);
  await waitFor(page, "the run=all outcome", () => document.body.dataset.sporadicSmoke, null, 900_000);
  const result = await attr(page, "sporadicSmoke");
  const ready = lines.findIndex((l) => l.includes("worker ready"));
  const outcome = lines.findIndex((l) => l.includes("SPORADIC smoke"));
  if (ready < 0 || (outcome >= 0 && ready > outcome)) fail("work finished before the worker said ready");
  if (!result.startsWith("ok:") || !result.includes("feasible=true")) fail(result);
  ok(`run=all: ${result}`);
  await context.close();
}

// 5. The first three steps of the tour, through the real worker, paged like a presenter.
{
  const { context, page } = await open(1280, 720, 1, `${base}#lesson=tour`);
  for (let step = 1; step <= 3; step++) {
    if (step > 1) {
      await page.mouse.click(1270, 712); // the status line: focus the canvas, press nothing
      await page.keyboard.press("PageDown");
    }
    await waitFor(page, `tour step ${step} complete`,
      (k) => (document.body.dataset.sporadicLesson ?? "").startsWith(`${k}/`) &&
             (document.body.dataset.sporadicLesson ?? "").includes("complete"), step);
    await page.waitForTimeout(1200);
    const report = await layout(page);
    checkLayout(report, `tour step ${step}`);
    if (!report.items.some((i) => i.name === "lesson")) fail(`tour step ${step}: no lesson card`);
    await page.screenshot({ path: `${out}/tour-step-${step}.png` });
    notBlank(`${out}/tour-step-${step}.png`, `tour step ${step}`);
    ok(`tour: ${await attr(page, "sporadicLesson")}`);
  }
  await context.close();
}

// 6. The same curve on one worker and on a pool of two: the same bytes.
{
  const one = await curveRun(browser, base, "example1", 1);
  const pool = await curveRun(browser, base, "example1", 2);
  if (one.error || pool.error) fail(`curve: ${one.error ?? pool.error}`);
  if (pool.pool !== 2) fail(`the curve ran on ${pool.pool} workers, not 2`);
  if (!one.fnv || one.fnv !== pool.fnv || one.bytes !== pool.bytes) {
    fail(`the pool's curve differs: ${one.bytes} bytes fnv ${one.fnv} vs ${pool.bytes} bytes fnv ${pool.fnv}`);
  }
  ok(`Example 1's curve: 1 worker ${one.ms} ms, 2 workers ${pool.ms} ms, the same ${pool.bytes} bytes (fnv ${pool.fnv})`);
}

// 7. The same Monte-Carlo on one worker and on a pool of two (its batches shared): the same
// bytes. 2000 paths: smaller runs (below 10⁶ path-steps) are not shared. The hash is of the
// answer alone (the message's job id depends on how many jobs the page ran before).
{
  const one = await monteCarloRun(browser, base, "example1", 1, 2000);
  const pool = await monteCarloRun(browser, base, "example1", 2, 2000);
  if (one.error || pool.error) fail(`Monte-Carlo: ${one.error ?? pool.error}`);
  if (pool.pool !== 2) fail(`the Monte-Carlo ran on ${pool.pool} workers, not 2`);
  if (!one.fnv || one.fnv !== pool.fnv || one.bytes !== pool.bytes) {
    fail(`the pool's Monte-Carlo differs: ${one.bytes} bytes fnv ${one.fnv} vs ${pool.bytes} bytes fnv ${pool.fnv}`);
  }
  ok(`Example 1's Monte-Carlo (2000 paths): 1 worker ${one.ms} ms, 2 workers ${pool.ms} ms, the same ${pool.bytes} bytes (fnv ${pool.fnv})`);
}

await browser.close();
console.log("BROWSER TEST OK");
