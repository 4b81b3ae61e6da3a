// Browser benchmark (opt-in, not CI): λ(γ) curves and a Monte-Carlo in headless Chromium on
// one Web Worker and on the pool (every core), the answers compared byte for byte (FNV of the
// encoded answer).
//
//   node tests/browser/bench.mjs BASE_URL [OUT.json]
//
// BASE_URL serves a release build (trunk build --release --dist target/dist-release).
// Writes OUT.json (default target/browser-bench.json), which scripts/bench.py puts in
// docs/benchmarks.md.
import { chromium } from "playwright-core";
import { writeFileSync } from "node:fs";
import { curveRun, monteCarloRun } from "./curve.mjs";

const base = process.argv[2] ?? "http://127.0.0.1:8765/release/";
const out = process.argv[3] ?? "target/browser-bench.json";
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
});
// The worker's Monte-Carlo kernels must be f64x2 arithmetic (engine/kernels.rs, `simd128`):
// the release build's fat LTO at opt-level "s" does not auto-vectorize, and once shipped the
// engine scalar, twice as slow, without anything else noticing.
{
  const { default: binaryen } = await import("binaryen");
  const wasm = new Uint8Array(await (await fetch(new URL("worker_bg.wasm", base))).arrayBuffer());
  const module = binaryen.readBinary(wasm);
  const text = module.emitText();
  module.dispose();
  const products = (text.match(/f64x2\.mul/g) ?? []).length;
  console.log(`worker wasm: ${wasm.length} bytes, ${products} f64x2.mul`);
  if (products === 0) {
    console.error("the worker's wasm has no f64x2 arithmetic: its Monte-Carlo kernels run scalar");
    process.exit(1);
  }
}
const rows = [];
// One run of a job in the browser moves by ±30 % with this machine's load, which once made a
// pool look slower than one worker (0.97×) and then 2.25× faster with no change to the pool.
// So one worker and the pool run in turn, several rounds, and the medians are reported.
const median = (v) => {
  const s = [...v].sort((a, b) => a - b);
  return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2;
};
const secs = (v) => v.map((ms) => (ms / 1000).toFixed(2)).join("/");
const fail = (r) => {
  if (r.error) {
    console.error(r.error);
    process.exit(1);
  }
  return r;
};
for (const [preset, rounds] of [["example1", 5], ["two-output", 1]]) {
  const one = [];
  const pool = [];
  let same = true;
  let last;
  for (let r = 0; r < rounds; r++) {
    const a = fail(await curveRun(browser, base, preset, 1));
    const b = fail(await curveRun(browser, base, preset, 0));
    same &&= a.fnv === b.fnv && a.bytes === b.bytes;
    one.push(a.ms);
    pool.push(b.ms);
    last = b;
  }
  console.log(`${preset}: 1 worker ${one.join("/")} ms, pool of ${last.pool} (${last.cores} cores) ${pool.join("/")} ms, answers ${same ? "identical" : "DIFFERENT"} (${last.bytes} bytes, fnv ${last.fnv})`);
  rows.push({
    what: `25-point λ(γ) curve, ${preset}, γ 0.02–0.12, pool of ${last.pool} workers` +
      (rounds > 1 ? `, median of ${rounds} runs in turn with 1 worker (pool ${secs(pool)} s)` : ""),
    time_s: median(pool) / 1000,
    baseline: `1 worker ${(median(one) / 1000).toFixed(2)} s` + (rounds > 1 ? ` (${secs(one)} s)` : ""),
    ratio: `${(median(one) / median(pool)).toFixed(2)}×${same ? ", same answer" : ", DIFFERENT answer"}`,
  });
  if (!same) process.exitCode = 1;
}
// The Monte-Carlo of Example 1 with 2000 paths (63 batches), three runs in each of three
// pages per pool size, in turn; the first run of a page is left out (the pool's helpers start
// during it). Each run draws new paths, so the answers are compared run by run.
{
  const one = [];
  const pool = [];
  let same = true;
  let last;
  for (let r = 0; r < 3; r++) {
    const a = fail(await monteCarloRun(browser, base, "example1", 1, 2000, 3));
    const b = fail(await monteCarloRun(browser, base, "example1", 0, 2000, 3));
    same &&= a.fnv === b.fnv && a.bytes === b.bytes;
    one.push(...a.all.slice(1));
    pool.push(...b.all.slice(1));
    last = b;
  }
  console.log(`Monte-Carlo: 1 worker ${one.join("/")} ms, pool of ${last.pool} ${pool.join("/")} ms, answers ${same ? "identical" : "DIFFERENT"} (${last.bytes} bytes, fnv ${last.fnv})`);
  rows.push({
    what: `Monte-Carlo, example1, 2000 paths × 2000 steps, pool of ${last.pool} workers, median of runs 2–3 of 3 pages each, in turn with 1 worker (pool ${secs(pool)} s)`,
    time_s: median(pool) / 1000,
    baseline: `1 worker ${(median(one) / 1000).toFixed(2)} s (${secs(one)} s)`,
    ratio: `${(median(one) / median(pool)).toFixed(2)}×${same ? ", same answer" : ", DIFFERENT answer"}`,
  });
  if (!same) process.exitCode = 1;
}
await browser.close();
writeFileSync(out, JSON.stringify({ rows }, null, 1));
