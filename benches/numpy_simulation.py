#!/usr/bin/env python3
"""The same exact Monte-Carlo as `cargo bench -p sporadic-core --bench simulation`, written
the way a NumPy user would: all paths stepped together by Φ_h = e^{F h} (one matrix-matrix
product per step), and each path with a sample inside a step redone exactly with SciPy's
expm (to the sample, the jump, then to the grid point). Example 1 with the paper's printed
design, λ = 2, h = 0.01 s, 20 s, 1024 paths, single process (NumPy's BLAS may use threads;
set OMP_NUM_THREADS=1 for a one-core number).

    pip install numpy scipy
    OMP_NUM_THREADS=1 python3 benches/numpy_simulation.py [paths]

Prints one JSON line with the time and the path-steps per second.
"""
import json
import sys
import time

import numpy as np
import scipy.linalg as sl


def closed_loop(s):
    pl, im, st, ob = s["plant"], s["internal_model"], s["stabilizer"], s["observer"]
    A, B, E, C, F = (np.array(pl[k], float) for k in "ABECF")
    G1, G2, K = (np.array(im[k], float) for k in ("G1", "G2", "K"))
    Az, Bz, Cz, Dz = (np.array(st[k], float) for k in "ABCD")
    Q, W = np.array(ob["Q"], float), np.array(ob["W"], float)
    S = np.array(s["exosystem"]["S"], float)
    npl, nzt, nz, p, q = A.shape[0], Az.shape[0], G1.shape[0], C.shape[0], S.shape[0]
    n = npl + nzt + nz
    Acl = np.block([[A, B @ Cz], [np.zeros((nzt, npl)), Az]])
    Bcl = np.vstack([B @ Dz, Bz]) @ K
    H1 = np.hstack([C, np.zeros((p, nzt))])
    Aext = np.block([[Acl, Bcl], [np.zeros((nz, npl + nzt)), G1]])
    H2 = np.hstack([H1, np.zeros((p, nz))])
    Ac = Aext + np.vstack([np.zeros((npl + nzt, p)), G2]) @ H2
    d = n + n + p + q
    Fcl = np.zeros((d, d))
    xp, zt, z = slice(0, npl), slice(npl, npl + nzt), slice(npl + nzt, n)
    c1, c2, w = slice(n, 2 * n), slice(2 * n, 2 * n + p), slice(2 * n + p, d)
    Fcl[xp, xp] = A
    Fcl[xp, zt] = B @ Cz
    Fcl[xp, z] = B @ Dz @ K
    Fcl[xp, w] = E
    Fcl[zt, zt] = Az
    Fcl[zt, z] = Bz @ K
    Fcl[z, z] = G1
    Fcl[z, c1] = G2 @ H2
    Fcl[c1, c1] = Ac
    Fcl[c1, c2] = Q
    Fcl[c2, c2] = W
    Fcl[w, w] = S
    J = np.eye(d)
    J[c2, :] = 0
    J[c2, c1] = -H2
    J[c2, xp] = C
    J[c2, w] = -F
    s0 = np.zeros(d)
    s0[w] = s["simulation"]["initial"]["w"]
    return Fcl, J, s0, np.hstack([C, np.zeros((p, d - npl - q)), -F])


def main():
    paths = int(sys.argv[1]) if len(sys.argv) > 1 else 1024
    s = json.load(open("assets/presets/example1-published.json"))
    lam, h, steps = s["sampling"]["rate"], 0.01, 2000
    Fcl, J, s0, Ce = closed_loop(s)
    rng = np.random.default_rng(1)
    t_start = time.perf_counter()
    phi = sl.expm(Fcl * h)
    S = np.tile(s0[:, None], (1, paths))
    next_sample = rng.exponential(1 / lam, paths)
    e_p = np.empty((steps + 1, paths))
    e_p[0] = (Ce @ S)[0]
    for k in range(steps):
        t0, t1 = k * h, (k + 1) * h
        hit = np.nonzero(next_sample <= t1)[0]
        pre = S[:, hit].copy()
        S = phi @ S
        for j, col in zip(hit, pre.T):
            x, t = col, t0
            while next_sample[j] <= t1:
                x = J @ (sl.expm(Fcl * (next_sample[j] - t)) @ x)
                t = next_sample[j]
                next_sample[j] += rng.exponential(1 / lam)
            S[:, j] = sl.expm(Fcl * (t1 - t)) @ x
        e_p[k + 1] = (Ce @ S)[0]
    elapsed = time.perf_counter() - t_start
    print(json.dumps({"paths": paths, "steps": steps, "seconds": elapsed,
                      "path_steps_per_second": paths * steps / elapsed,
                      "mean_e_p_at_20s": float(e_p[-1].mean()), "numpy": np.__version__}))


if __name__ == "__main__":
    main()
