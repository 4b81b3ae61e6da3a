#!/usr/bin/env python3
"""Reference values for the pure-Rust `blas` and `lapack` crates, computed once by a real
LAPACK (the one SciPy ships) and kept in the repository, so the Rust tests compare against an
independent implementation without linking a system library.

    pip install numpy scipy
    python3 scripts/make_linalg_fixtures.py

Writes crates/blas/tests/fixtures/scipy.json and crates/lapack/tests/fixtures/scipy.json.
Matrices are stored column-major as flat lists with their shape; ipiv is 1-based (LAPACK's
convention; SciPy's wrappers return it 0-based and we add 1).
"""
import json
import pathlib

import numpy as np
import scipy
import scipy.linalg.lapack as la

ROOT = pathlib.Path(__file__).resolve().parent.parent
rng = np.random.default_rng(20261212)


def mat(a):
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        a = a.reshape(-1, 1)
    return {"rows": a.shape[0], "cols": a.shape[1], "data": a.flatten(order="F").tolist()}


def gemm_cases():
    cases = []
    for ta in "NT":
        for tb in "NT":
            m, n, k = 7, 5, 6
            a = rng.standard_normal((m, k) if ta == "N" else (k, m))
            b = rng.standard_normal((k, n) if tb == "N" else (n, k))
            c = rng.standard_normal((m, n))
            alpha, beta = 1.3, -0.7
            opa = a if ta == "N" else a.T
            opb = b if tb == "N" else b.T
            out = alpha * opa @ opb + beta * c
            cases.append({"transa": ta, "transb": tb, "m": m, "n": n, "k": k,
                          "alpha": alpha, "beta": beta, "a": mat(a), "b": mat(b),
                          "c": mat(c), "expected": mat(out)})
    return cases


def syrk_cases():
    cases = []
    for trans in "NT":
        n, k = 6, 4
        a = rng.standard_normal((n, k) if trans == "N" else (k, n))
        c = rng.standard_normal((n, n))
        c = c + c.T
        alpha, beta = 0.9, 0.4
        opa = a if trans == "N" else a.T
        b = rng.standard_normal(a.shape)  # stored like a
        opb = b if trans == "N" else b.T
        cases.append({"trans": trans, "n": n, "k": k, "alpha": alpha, "beta": beta,
                      "a": mat(a), "b": mat(b), "c": mat(c),
                      "syrk": mat(alpha * opa @ opa.T + beta * c),
                      "syr2k": mat(alpha * (opa @ opb.T + opb @ opa.T) + beta * c)})
    return cases


def spd(n):
    x = rng.standard_normal((n, n))
    return x @ x.T + n * np.eye(n)


def lapack_cases():
    out = {"scipy": scipy.__version__, "numpy": np.__version__}
    # Cholesky, positive definite and indefinite (info = order of the failing minor).
    a = spd(7)
    c, info = la.dpotrf(a, lower=1, clean=1)
    out["potrf_spd"] = {"a": mat(a), "l": mat(np.tril(c)), "info": int(info)}
    ind = spd(6)
    ind[3, 3] = -50.0
    _, info = la.dpotrf(ind, lower=1)
    out["potrf_indefinite"] = {"a": mat(ind), "info": int(info)}
    rhs = rng.standard_normal((7, 3))
    out["potrs"] = {"a": mat(a), "b": mat(rhs), "x": mat(np.linalg.solve(a, rhs))}
    # LU solve, regular and exactly singular.
    g = rng.standard_normal((6, 6))
    rhs = rng.standard_normal((6, 2))
    lu, piv, x, info = la.dgesv(g, rhs)
    out["gesv"] = {"a": mat(g), "b": mat(rhs), "lu": mat(lu), "ipiv": (piv + 1).tolist(),
                   "x": mat(x), "info": int(info)}
    sing = rng.standard_normal((5, 5))
    sing[:, 2] = 0.0
    _, _, _, info = la.dgesv(sing, rng.standard_normal((5, 1)))
    out["gesv_singular"] = {"a": mat(sing), "info": int(info)}
    # Symmetric eigen (syevr, all eigenvalues).
    s = rng.standard_normal((8, 8))
    s = s + s.T
    w, z, m, isuppz, info = la.dsyevr(s, compute_v=1, range="A", lower=0)
    out["syevr"] = {"a": mat(s), "w": w[:m].tolist(), "z": mat(z[:, :m]), "info": int(info)}
    wi, _, mi, _, _ = la.dsyevr(s, compute_v=0, range="I", il=3, iu=5)
    out["syevr_index_3_5"] = {"w": wi[:mi].tolist()}
    wv, _, mv, _, _ = la.dsyevr(s, compute_v=0, range="V", vl=-1.0, vu=2.5)
    out["syevr_value_m1_2p5"] = {"w": wv[:mv].tolist()}
    # SVD, square, tall and wide.
    for name, shape in [("square", (7, 7)), ("tall", (8, 5)), ("wide", (4, 6))]:
        b = rng.standard_normal(shape)
        u, sv, vt, info = la.dgesdd(b, compute_uv=1, full_matrices=0)
        out[f"gesdd_{name}"] = {"a": mat(b), "s": sv.tolist(), "u": mat(u), "vt": mat(vt),
                                "info": int(info)}
    rank_def = rng.standard_normal((6, 3)) @ rng.standard_normal((3, 6))
    out["gesvd_rank3"] = {"a": mat(rank_def),
                          "s": np.linalg.svd(rank_def, compute_uv=False).tolist()}
    return out


def main():
    blas = {"gemm": gemm_cases(), "syrk": syrk_cases(), "scipy": scipy.__version__}
    (ROOT / "crates/blas/tests/fixtures/scipy.json").write_text(json.dumps(blas, indent=1))
    (ROOT / "crates/lapack/tests/fixtures/scipy.json").write_text(
        json.dumps(lapack_cases(), indent=1))
    print("fixtures written")


if __name__ == "__main__":
    main()
