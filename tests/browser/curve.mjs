// Jobs run in the browser app the way a user starts them (a key: K for the λ(γ) curve, M for
// the Monte-Carlo), on a pool of `workers` Web Workers (`?workers=N`; 0: the browser's cores).
// Returns the job's time as the app reports it, the answer's size and its FNV hash (logged by
// the web back end), and the pool size it used. With `runs` > 1 the job runs again in the same
// page (the pool's workers already started) and the last run is reported; `all` has each time.
export async function jobRun(browser, base, { preset, workers, key, label, fragment = "", timeoutMs = 600_000, runs = 1 }) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 720 } });
  const page = await context.newPage();
  const lines = [];
  page.on("console", (m) => lines.push(m.text()));
  const url = `${base}${workers ? `?workers=${workers}` : ""}#preset=${preset}${fragment}`;
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.sporadicLayout, null, { timeout: 120_000 });
  await page.waitForTimeout(2500);
  const cores = await page.evaluate(() => navigator.hardwareConcurrency);
  await page.keyboard.press("Escape");
  await page.mouse.move(900, 400);
  await page.waitForTimeout(300);
  let start = lines.length;
  let done = null;
  const all = [];
  for (let run = 0; run < runs; run++) {
    start = lines.length;
    await page.keyboard.press(key);
    const t0 = Date.now();
    done = null;
    while (Date.now() - t0 < timeoutMs) {
      done = lines.slice(start).find((l) => l.includes("last-job: ") && label.test(l));
      if (done) break;
      const failed = lines.slice(start).find((l) => /failed|panicked|error/i.test(l) && !/favicon/.test(l));
      if (failed) {
        await context.close();
        return { error: `the job failed: ${failed}`, lines };
      }
      await page.waitForTimeout(200);
    }
    if (!done) break;
    all.push(Number(/ (\d+) ms$/.exec(done)?.[1] ?? /([\d.]+) s$/.exec(done)?.[1] * 1000));
  }
  await context.close();
  if (!done) return { error: `no answer within ${timeoutMs / 1000} s`, lines };
  const ms = all[all.length - 1];
  const answers = lines.slice(start).filter((l) => l.includes("worker answer for job"));
  const last = answers[answers.length - 1] ?? "";
  const m = /: (\d+) bytes, fnv ([0-9a-f]+)/.exec(last);
  const shared = lines.slice(start).find((l) => /workers share its/.test(l));
  const pool = shared ? Number(/(\d+) workers share/.exec(shared)[1]) : 1;
  return { ms, all, bytes: m ? Number(m[1]) : null, fnv: m ? m[2] : null, pool, cores, done };
}

// The λ(γ) curve of a preset (the K key).
export async function curveRun(browser, base, preset, workers, timeoutMs = 600_000) {
  return jobRun(browser, base, { preset, workers, key: "k", label: /λ\(γ\) curve/, timeoutMs });
}

// The Monte-Carlo of a preset (the M key), with `paths` paths when given.
export async function monteCarloRun(browser, base, preset, workers, paths, runs = 1, timeoutMs = 600_000) {
  const fragment = paths ? `&paths=${paths}` : "";
  return jobRun(browser, base, { preset, workers, key: "m", label: /Monte-Carlo/, fragment, timeoutMs, runs });
}
