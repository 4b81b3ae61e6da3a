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
for (const preset of ["example1", "two-output"]) {
  const one = await curveRun(browser, base, preset, 1);
  const pool = await curveRun(browser, base, preset, 0);
  if (one.error || pool.error) {
    console.error(one.error ?? pool.error);
    process.exit(1);
  }
  const same = one.fnv === pool.fnv && one.bytes === pool.bytes;
  console.log(`${preset}: 1 worker ${one.ms} ms, pool of ${pool.pool} (${pool.cores} cores) ${pool.ms} ms, answers ${same ? "identical" : "DIFFERENT"} (${pool.bytes} bytes, fnv ${pool.fnv})`);
  rows.push({
    what: `25-point λ(γ) curve, ${preset}, γ 0.02–0.12, pool of ${pool.pool} workers`,
    time_s: pool.ms / 1000,
    baseline: `1 worker ${(one.ms / 1000).toFixed(2)} s`,
    ratio: `${(one.ms / pool.ms).toFixed(2)}×${same ? ", same answer" : ", DIFFERENT answer"}`,
  });
  if (!same) process.exitCode = 1;
}
// The Monte-Carlo of Example 1 with 2000 paths (63 batches), three runs in one page each: the
// last one is reported (the pool's helpers are running by then; each run draws new paths, so
// the answers are compared run by run).
{
  const one = await monteCarloRun(browser, base, "example1", 1, 2000, 3);
  const pool = await monteCarloRun(browser, base, "example1", 0, 2000, 3);
  if (one.error || pool.error) {
    console.error(one.error ?? pool.error);
    process.exit(1);
  }
  const same = one.fnv === pool.fnv && one.bytes === pool.bytes;
  console.log(`Monte-Carlo: 1 worker ${one.all.join("/")} ms, pool of ${pool.pool} ${pool.all.join("/")} ms, answers ${same ? "identical" : "DIFFERENT"} (${pool.bytes} bytes, fnv ${pool.fnv})`);
  rows.push({
    what: `Monte-Carlo, example1, 2000 paths × 2000 steps, pool of ${pool.pool} workers (third run)`,
    time_s: pool.ms / 1000,
    baseline: `1 worker ${(one.ms / 1000).toFixed(2)} s`,
    ratio: `${(one.ms / pool.ms).toFixed(2)}×${same ? ", same answer" : ", DIFFERENT answer"}`,
  });
  if (!same) process.exitCode = 1;
}
await browser.close();
writeFileSync(out, JSON.stringify({ rows }, null, 1));
