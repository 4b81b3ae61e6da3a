#!/usr/bin/env python3
"""Reference timing of the observer LMI (23) with CVXPY + Clarabel (real LAPACK via SciPy),
for the ratio against `cargo bench -p sporadic-core --bench synthesis`.

    pip install cvxpy clarabel numpy
    python3 benches/cvxpy_reference.py [assets/presets/example1.json] [--check]
    sporadic-cli check assets/presets/two-output.json > /tmp/two.json
    python3 benches/cvxpy_reference.py assets/presets/two-output.json --one-solve --decay=0.05 \
        --matrices=/tmp/two.json

(`--one-solve`: only the first item, at γ = `--decay`, default 0.1; the `two-output` row.
`--matrices`: 𝔄 and H2 from `sporadic-cli check`'s `design.extended` and `design.h2`, for a
scenario that leaves its internal model and stabilizer to the design, as `two-output` does;
the LMI and its solve are still this script's own.)

Builds 𝔄 and H2 from the scenario exactly as MATH.md §3 says, then times, in one process:
  * one feasibility SDP at (λ, γ) = (scenario rate, 0.1): P1 ⪰ I, P2 ⪰ I, LMI ⪯ −εI,
    minimize trace P (the same normalization as the Rust core);
  * γ_max(λ) by the same certified bisection;
  * the 25-point λ(γ) curve for γ in [0.02, 0.12]: for p = 1 the single SDP for λ* with
    P2 = 1, then the certified back-off and bisection of the Rust core.
Prints one JSON line with the timings and the results.
"""
import json
import sys
import warnings
import time

import cvxpy as cp
import numpy as np

warnings.filterwarnings("ignore", message="Solution may be inaccurate")
MARGIN = 1e-3
TOL = 1e-3


def extended_matrices(s):
    pl, im, st = s["plant"], s["internal_model"], s["stabilizer"]
    A, B, E, C = (np.array(pl[k], float) for k in "ABEC")
    G1, G2, K = (np.array(im[k], float) for k in ("G1", "G2", "K"))
    Az, Bz, Cz, Dz = (np.array(st[k], float) for k in "ABCD")
    npl, nzeta, nz, p = A.shape[0], Az.shape[0], G1.shape[0], C.shape[0]
    Acl = np.block([[A, B @ Cz], [np.zeros((nzeta, npl)), Az]])
    Bcl = np.vstack([B @ Dz, Bz]) @ K
    H1 = np.hstack([C, np.zeros((p, nzeta))])
    Aext = np.block([[Acl, Bcl], [np.zeros((nz, npl + nzeta)), G1]])
    H2 = np.hstack([H1, np.zeros((p, nz))])
    return Aext, H2


def lmi_blocks(Aext, H2, P1, P2, Qb, Rb, gamma, lam):
    """The blocks of Theorem 1's LMI, for variables (cvxpy) or values (numpy) alike."""
    b11 = P1 @ Aext - Qb @ H2
    b11 = b11 + b11.T + gamma * P1
    b12 = -Aext.T @ H2.T @ P2 + H2.T @ Rb.T - Qb
    b22 = Rb + Rb.T + (gamma - lam) * P2
    return [[b11, b12], [b12.T, b22]]


def lmi_expr(*args):
    return cp.bmat(lmi_blocks(*args))


def lmi_value(*args):
    return np.block(lmi_blocks(*args))


# Clarabel's own solve time of each feasibility SDP (without CVXPY's compilation).
SOLVER_TIMES = []


def feasibility(Aext, H2, lam, gamma):
    n, p = Aext.shape[0], H2.shape[0]
    P1 = cp.Variable((n, n), symmetric=True)
    P2 = cp.Variable((p, p), symmetric=True)
    Qb = cp.Variable((n, p))
    Rb = cp.Variable((p, p))
    L = lmi_expr(Aext, H2, P1, P2, Qb, Rb, gamma, lam)
    cons = [-L - MARGIN * np.eye(n + p) >> 0, P1 - np.eye(n) >> 0, P2 - np.eye(p) >> 0]
    prob = cp.Problem(cp.Minimize(cp.trace(P1) + cp.trace(P2)), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError:
        return False
    SOLVER_TIMES.append(prob.solver_stats.solve_time)
    if P1.value is None or prob.status not in ("optimal", "optimal_inaccurate"):
        return False
    M = lmi_value(Aext, H2, P1.value, P2.value, Qb.value, Rb.value, gamma, lam)
    lmax = np.linalg.eigvalsh((M + M.T) / 2).max()
    pmin = min(np.linalg.eigvalsh(P1.value).min(), np.linalg.eigvalsh(P2.value).min())
    return bool(lmax < 0 and lmax <= -0.5 * MARGIN and pmin >= 0.5)


def lambda_star(Aext, H2, gamma):
    n = Aext.shape[0]
    P1 = cp.Variable((n, n), symmetric=True)
    Qb = cp.Variable((n, 1))
    Rb = cp.Variable((1, 1))
    lam = cp.Variable()
    P2 = np.eye(1)
    L = lmi_expr(Aext, H2, P1, P2, Qb, Rb, gamma, 0.0)
    reset = np.zeros((n + 1, n + 1))
    reset[n, n] = 1.0
    cons = [-(L - lam * reset) >> 0, P1 - 1e-9 * np.eye(n) >> 0]
    prob = cp.Problem(cp.Minimize(lam), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError:
        return None
    return None if lam.value is None else float(lam.value)


def min_rate(Aext, H2, gamma):
    abscissa = np.linalg.eigvals(Aext).real.max()
    necessary = max(0.0, gamma + 2 * abscissa)
    lo, best = necessary, None
    star = lambda_star(Aext, H2, gamma) if H2.shape[0] == 1 else None
    if star is not None and star > 0:
        delta = TOL
        for _ in range(8):
            rate = star * (1 + delta) + 1e-9
            if feasibility(Aext, H2, rate, gamma):
                best = rate
                break
            lo = max(lo, rate)
            delta *= 4
        if best is not None:
            below = max(star * (1 - TOL), necessary)
            if below > necessary:
                if feasibility(Aext, H2, below, gamma):
                    best, lo = below, necessary
                else:
                    lo = max(lo, below)
    if best is None:
        hi = max(2 * lo, lo + 1)
        while hi <= 1e6:
            if feasibility(Aext, H2, hi, gamma):
                best = hi
                break
            lo, hi = hi, 2 * hi
    if best is None:
        return None
    hi = best
    while hi - lo > TOL * hi:
        mid = 0.5 * (lo + hi)
        if feasibility(Aext, H2, mid, gamma):
            hi = mid
        else:
            lo = mid
    return hi


def max_decay(Aext, H2, lam):
    upper = lam - 2 * np.linalg.eigvals(Aext).real.max()
    lo, hi, gamma, best = 0.0, upper, upper * TOL, None
    for _ in range(61):
        if feasibility(Aext, H2, lam, gamma):
            lo, best = gamma, gamma
        else:
            hi = gamma
            if best is None:
                break
        if hi - lo <= TOL * hi:
            break
        gamma = 0.5 * (lo + hi)
    return best


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    path = args[0] if args else "assets/presets/example1.json"
    scenario = json.load(open(path))
    lam = scenario["sampling"]["rate"]
    t_start = time.perf_counter()
    matrices = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--matrices=")), None)
    if matrices:
        design = json.load(open(matrices))["design"]
        Aext, H2 = np.array(design["extended"], float), np.array(design["h2"], float)
    else:
        Aext, H2 = extended_matrices(scenario)
    decay = next((float(a.split("=", 1)[1]) for a in sys.argv if a.startswith("--decay=")), 0.1)
    feasibility(Aext, H2, lam, decay)  # warm-up: CVXPY's first call compiles
    t0 = time.perf_counter()
    reps = 20
    for _ in range(reps):
        ok = feasibility(Aext, H2, lam, decay)
    t_one = (time.perf_counter() - t0) / reps
    one_solver = sorted(SOLVER_TIMES[-reps:])[reps // 2]
    if "--one-solve" in sys.argv:
        print(json.dumps({"scenario": path, "sampling_rate": lam, "decay_rate": decay,
                          "one_solve_s": t_one, "one_solve_feasible": ok,
                          "one_solve_solver_s": one_solver, "cvxpy": cp.__version__}))
        return
    t0 = time.perf_counter()
    gmax = max_decay(Aext, H2, lam)
    t_gmax = time.perf_counter() - t0
    grid = np.linspace(0.02, 0.12, 25)
    t0 = time.perf_counter()
    curve = [min_rate(Aext, H2, g) for g in grid]
    t_curve = time.perf_counter() - t0
    print(json.dumps({
        "scenario": path,
        "one_solve_s": t_one,
        "one_solve_feasible": ok,
        "one_solve_solver_s": one_solver,
        "decay_rate_max": gmax,
        "max_decay_s": t_gmax,
        "curve_25_points_s": t_curve,
        "whole_process_s": time.perf_counter() - t_start,
        "curve": [[float(g), c] for g, c in zip(grid, curve)],
        "cvxpy": cp.__version__,
    }))


if __name__ == "__main__":
    main()
