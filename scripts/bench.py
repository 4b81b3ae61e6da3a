#!/usr/bin/env python3
"""Runs every benchmark of docs/benchmarks.md in one session and rewrites that file.

    pip install cvxpy clarabel numpy scipy      # the references
    python3 scripts/bench.py [--quick]           # ~10 minutes (--quick: fewer repetitions)

Opt-in, not a CI step. What it measures, each in the same run as its baseline:
  * criterion (`cargo bench -p sporadic-core`): one LMI (23) solve on Example 1 and on
    `two-output`, the Monte-Carlo engine on 1 thread (path-steps per second);
  * whole processes of the release CLI (best of N wall-clock runs): the 25-point λ(γ) curve
    of Example 1, the 10-point curve of `two-output` on 1 and 2 threads, a 2000-path ×
    6000-step Monte-Carlo on 1 thread;
  * benches/cvxpy_reference.py (CVXPY + Clarabel) and benches/numpy_simulation.py (NumPy,
    one BLAS thread) for the ratios;
  * the release web build's wasm sizes, gzip -9, if `target/dist-release` exists (build it
    with `trunk build --release --dist target/dist-release`).
The browser rows come from tests/browser/bench.mjs when it has been run (its JSON in
target/browser-bench.json).
"""
import gzip
import json
import os
import platform
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.path.join(ROOT, "target", "release", "sporadic-cli")
QUICK = "--quick" in sys.argv


def run(cmd, env=None, capture=True):
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.run(cmd, cwd=ROOT, env=e, capture_output=capture, text=True, check=True)


def best_wall(cmd, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       check=True)
        times.append(time.perf_counter() - t)
    return min(times), max(times)


def criterion(name):
    """Median of a criterion benchmark, seconds."""
    path = os.path.join(ROOT, "target", "criterion", *name.split("/"), "new", "estimates.json")
    with open(path) as f:
        return json.load(f)["median"]["point_estimate"] * 1e-9


def machine():
    cpu = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    rustc = run(["rustc", "--version"]).stdout.strip()
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}; {rustc}"


def main():
    repeat = 2 if QUICK else 5
    run(["cargo", "build", "--release", "-p", "sporadic-cli"], capture=False)
    print("criterion benches…", file=sys.stderr)
    run(["cargo", "bench", "-p", "sporadic-core", "--bench", "synthesis", "--",
         "lmi_solve|lmi_probe"], capture=False)
    run(["cargo", "bench", "-p", "sporadic-core", "--bench", "simulation", "--",
         "engine_threads_1"], capture=False)
    rows = {}
    rows["lmi_ex1"] = criterion("lmi_solve")
    rows["lmi_two"] = criterion("slow/lmi_solve_two_output")
    rows["lmi_probe"] = criterion("lmi_probe")
    engine = criterion("monte_carlo/engine_threads_1")
    print("CLI whole processes…", file=sys.stderr)
    ex1 = "assets/presets/example1.json"
    two = "assets/presets/two-output.json"
    rows["curve_ex1"] = best_wall([CLI, "curve", ex1, "--decay-from", "0.02", "--decay-to",
                                   "0.12", "--points", "25", "--threads", "1"], repeat)
    rows["curve_two_1"] = best_wall([CLI, "curve", two, "--decay-from", "0.02", "--decay-to",
                                     "0.3", "--points", "10", "--threads", "1"],
                                    1 if QUICK else 2)
    rows["curve_two_2"] = best_wall([CLI, "curve", two, "--decay-from", "0.02", "--decay-to",
                                     "0.3", "--points", "10", "--threads", "2"],
                                    1 if QUICK else 2)
    # The browser benchmark's curve, natively on the same 2 cores.
    rows["curve_two_25_2"] = best_wall([CLI, "curve", two, "--decay-from", "0.02", "--decay-to",
                                        "0.12", "--points", "25", "--threads", "2"], 1)
    sim = best_wall([CLI, "simulate", ex1, "--paths", "2000", "--horizon", "60", "--threads",
                     "1"], repeat)
    # The browser benchmark's Monte-Carlo (Example 1's horizon of 20 s), natively.
    rows["sim_2000_1"] = best_wall([CLI, "simulate", ex1, "--paths", "2000", "--threads", "1"],
                                   repeat)
    rows["sim_2000_2"] = best_wall([CLI, "simulate", ex1, "--paths", "2000", "--threads", "2"],
                                   repeat)
    print("references…", file=sys.stderr)
    cvx = json.loads(run(["python3", "benches/cvxpy_reference.py", ex1]).stdout.strip()
                     .splitlines()[-1])
    # The two-output row's reference at the Rust bench's (λ, γ) = (6, 0.05). Python Clarabel
    # (PyPI wheel, built with faer) uses the same "auto" KKT rule and, by default, all cores.
    # 𝔄 and H2 from `check` (two-output leaves its internal model to the design).
    check_json = os.path.join(ROOT, "target", "two-output-check.json")
    with open(check_json, "w") as f:
        f.write(run([CLI, "check", two]).stdout)
    cvx_two = json.loads(run(["python3", "benches/cvxpy_reference.py", two, "--one-solve",
                              "--decay=0.05", f"--matrices={check_json}"])
                         .stdout.strip().splitlines()[-1])
    npy = json.loads(run(["python3", "benches/numpy_simulation.py", "256"],
                         env={"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
                     .stdout.strip().splitlines()[-1])
    # The engine bench: 1024 paths × 2000 steps of Example 1 (benches/simulation.rs).
    engine_rate = 1024 * 2000 / engine
    numpy_rate = npy["path_steps_per_second"]
    sim_rate = 2000 * 6000 / sim[0]
    sizes = None
    dist = os.path.join(ROOT, "target", "dist-release")
    if os.path.isdir(dist):
        sizes = {}
        for f in os.listdir(dist):
            if f.endswith(".wasm"):
                with open(os.path.join(dist, f), "rb") as fh:
                    sizes["worker" if f.startswith("worker") else "app"] = len(
                        gzip.compress(fh.read(), 9))
    browser = None
    bpath = os.path.join(ROOT, "target", "browser-bench.json")
    if os.path.exists(bpath):
        with open(bpath) as f:
            browser = json.load(f)

    def ms(x):
        return f"{x * 1e3:.2f} ms"

    def s(x):
        return f"{x[0]:.2f} s (worst {x[1]:.2f} s)"

    lines = [
        "# Benchmarks",
        "",
        "Regenerated by `python3 scripts/bench.py` (opt-in, ~10 minutes; not a CI step), every",
        "number of a table from the same run. Criterion rows are medians; whole-process rows",
        "are the best wall-clock time of several runs of the release CLI.",
        "",
        f"Machine: {machine()}. Run: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
        "",
        "| what | Sporadic | baseline (same run) | ratio |",
        "|---|---|---|---|",
        f"| one LMI (23) solve, Example 1 (n = 8, p = 1), criterion | {ms(rows['lmi_ex1'])} "
        f"| CVXPY + Clarabel {ms(cvx['one_solve_s'])} (its solver time "
        f"{ms(cvx['one_solve_solver_s'])}) "
        f"| {cvx['one_solve_s'] / rows['lmi_ex1']:.1f}× (solver: "
        f"{cvx['one_solve_solver_s'] / rows['lmi_ex1']:.1f}×) |",
        f"| the same LMI as a search's probe (dense interior-point method, `ipm.rs`), criterion "
        f"| {ms(rows['lmi_probe'])} | clarabel, the row above, {ms(rows['lmi_ex1'])} "
        f"| {rows['lmi_ex1'] / rows['lmi_probe']:.1f}× |",
        f"| one LMI (23) solve, `two-output` (n = 18, p = 2), criterion | {ms(rows['lmi_two'])} "
        f"| CVXPY + Clarabel {ms(cvx_two['one_solve_s'])} (its solver time "
        f"{ms(cvx_two['one_solve_solver_s'])}; its 'auto' KKT rule, all cores) "
        f"| {cvx_two['one_solve_s'] / rows['lmi_two']:.1f}× (solver: "
        f"{cvx_two['one_solve_solver_s'] / rows['lmi_two']:.1f}×) |",
        f"| 25-point λ(γ) curve, Example 1, whole CLI process, 1 thread | {s(rows['curve_ex1'])} "
        f"| CVXPY {cvx['curve_25_points_s']:.2f} s "
        f"| {cvx['curve_25_points_s'] / rows['curve_ex1'][0]:.1f}× |",
        f"| 10-point curve, `two-output`, γ 0.02–0.3, whole process, 1 thread "
        f"| {s(rows['curve_two_1'])} | – | – |",
        f"| the same, 2 threads | {s(rows['curve_two_2'])} | 1 thread "
        f"| {rows['curve_two_1'][0] / rows['curve_two_2'][0]:.2f}× |",
        f"| Monte-Carlo engine, Example 1, 1 thread, criterion | {engine_rate:.3g} path-steps/s "
        f"| NumPy {numpy_rate:.3g} path-steps/s | {engine_rate / numpy_rate:.0f}× |",
        f"| `sporadic-cli simulate`, 2000 paths × 6000 steps, whole process, 1 thread "
        f"| {sim_rate:.3g} path-steps/s ({sim[0]:.2f} s) | NumPy {numpy_rate:.3g} "
        f"| {sim_rate / numpy_rate:.0f}× |",
    ]
    lines.append(f"| 25-point curve, `two-output`, γ 0.02–0.12, whole process, 2 threads (the browser "
                 f"row's native baseline) | {s(rows['curve_two_25_2'])} | – | – |")
    lines.append(f"| Monte-Carlo, Example 1, 2000 paths × 2000 steps, whole process, 2 threads (the "
                 f"browser row's native baseline) | {s(rows['sim_2000_2'])} | 1 thread "
                 f"{rows['sim_2000_1'][0]:.2f} s | {rows['sim_2000_1'][0] / rows['sim_2000_2'][0]:.2f}× |")
    if sizes:
        lines.append(f"| release wasm, gzip -9 | app {sizes.get('app', 0) / 1e6:.3f} MB + worker "
                     f"{sizes.get('worker', 0) / 1e6:.3f} MB | – | – |")
    if browser:
        for row in browser.get("rows", []):
            lines.append(f"| browser: {row['what']} | {row['time_s']:.2f} s | "
                         f"{row.get('baseline', '–')} | {row.get('ratio', '–')} |")
    lines += [
        "",
        "Commands (what the script runs):",
        "",
        "    cargo bench -p sporadic-core --bench synthesis -- 'lmi_solve|lmi_probe'",
        "    cargo bench -p sporadic-core --bench simulation -- engine_threads_1",
        "    sporadic-cli curve assets/presets/example1.json --decay-from 0.02 --decay-to 0.12 "
        "--points 25 --threads 1",
        "    sporadic-cli curve assets/presets/two-output.json --decay-from 0.02 --decay-to 0.3 "
        "--points 10 --threads 1|2",
        "    sporadic-cli simulate assets/presets/example1.json --paths 2000 --horizon 60 "
        "--threads 1",
        "    sporadic-cli simulate assets/presets/example1.json --paths 2000 --threads 1|2",
        "    node tests/browser/bench.mjs http://127.0.0.1:8765/release/   (before this script; "
        "its JSON is read from target/browser-bench.json)",
        "    python3 benches/cvxpy_reference.py assets/presets/example1.json",
        "    sporadic-cli check assets/presets/two-output.json > target/two-output-check.json",
        "    python3 benches/cvxpy_reference.py assets/presets/two-output.json --one-solve "
        "--decay=0.05 --matrices=target/two-output-check.json",
        "    OMP_NUM_THREADS=1 python3 benches/numpy_simulation.py 256",
        "",
        "The analysis of these numbers (what dominates each row, what was tried) is in the",
        "performance issue's note; this file holds only what the script measured.",
        "",
    ]
    with open(os.path.join(ROOT, "docs", "benchmarks.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
