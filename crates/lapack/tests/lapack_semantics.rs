//! The LAPACK subset: reconstruction residuals on random matrices (A = LLᵀ, A = VΛVᵀ,
//! A = UΣVᵀ), workspace queries, `info` codes on singular, indefinite and illegal input, and
//! agreement with values computed by SciPy's LAPACK (`scripts/make_linalg_fixtures.py`).

#![allow(clippy::too_many_arguments, clippy::needless_range_loop)]

use lapack::*;
use serde_json::Value;

/// SplitMix64 mapped to [-1, 1): deterministic inputs without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn fill(&mut self, len: usize) -> Vec<f64> {
        (0..len).map(|_| self.next()).collect()
    }
}

/// Column-major product of op(A) (m × k) and op(B) (k × n) through our own `blas::dgemm`.
fn product(
    ta: u8,
    tb: u8,
    m: usize,
    n: usize,
    k: usize,
    a: &[f64],
    lda: usize,
    b: &[f64],
    ldb: usize,
) -> Vec<f64> {
    let mut c = vec![0.0; m * n];
    unsafe {
        blas::dgemm(
            ta, tb, m as i32, n as i32, k as i32, 1.0, a, lda as i32, b, ldb as i32, 0.0, &mut c,
            m as i32,
        )
    };
    c
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// A random symmetric positive definite n × n matrix with leading dimension `ld`.
fn spd(rng: &mut Rng, n: usize, ld: usize) -> Vec<f64> {
    let x = rng.fill(n * n);
    let xxt = product(b'N', b'T', n, n, n, &x, n, &x, n);
    let mut a = vec![f64::NAN; ld * n];
    for j in 0..n {
        for i in 0..n {
            a[j * ld + i] = xxt[j * n + i] + if i == j { n as f64 } else { 0.0 };
        }
    }
    a
}

fn compact(a: &[f64], rows: usize, cols: usize, ld: usize) -> Vec<f64> {
    (0..cols)
        .flat_map(|j| a[j * ld..j * ld + rows].to_vec())
        .collect()
}

#[test]
fn potrf_reconstructs_random_spd_matrices_in_both_triangles() {
    let mut rng = Rng(1);
    for n in 1..=12 {
        let ld = n + 2;
        let a = spd(&mut rng, n, ld);
        for &uplo in b"LU" {
            let mut f = a.clone();
            let mut info = -99;
            unsafe { dpotrf(uplo, n as i32, &mut f, ld as i32, &mut info) };
            assert_eq!(info, 0);
            // Zero the other triangle and the padding: factor is L (lower) or U (upper).
            let mut t = vec![0.0; n * n];
            for j in 0..n {
                for i in 0..n {
                    let keep = if uplo == b'L' { i >= j } else { i <= j };
                    if keep {
                        t[j * n + i] = f[j * ld + i];
                    }
                }
            }
            let rebuilt = if uplo == b'L' {
                product(b'N', b'T', n, n, n, &t, n, &t, n)
            } else {
                product(b'T', b'N', n, n, n, &t, n, &t, n)
            };
            let err = max_abs_diff(&rebuilt, &compact(&a, n, n, ld));
            assert!(
                err < 1e-12 * n as f64 * n as f64,
                "n={n} {}: {err}",
                uplo as char
            );
            // Padding rows were not touched.
            for j in 0..n {
                for i in n..ld {
                    assert!(f[j * ld + i].is_nan());
                }
            }
            // potrs with that factor solves A X = B.
            let b = rng.fill(n * 3);
            let mut x = b.clone();
            unsafe {
                dpotrs(
                    uplo, n as i32, 3, &f, ld as i32, &mut x, n as i32, &mut info,
                )
            };
            assert_eq!(info, 0);
            let ax = product(b'N', b'N', n, 3, n, &a, ld, &x, n);
            assert!(max_abs_diff(&ax, &b) < 1e-10);
        }
    }
}

#[test]
fn potrf_reports_the_order_of_the_first_non_positive_minor() {
    let mut a = vec![4.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 9.0];
    let mut info = 0;
    unsafe { dpotrf(b'L', 3, &mut a, 3, &mut info) };
    assert_eq!(info, 2, "[[4,2],[2,1]] is singular: the second minor fails");
    let mut nan = vec![1.0, 0.0, 0.0, f64::NAN];
    unsafe { dpotrf(b'U', 2, &mut nan, 2, &mut info) };
    assert_eq!(info, 2);
}

#[test]
fn illegal_arguments_give_negative_info() {
    let mut info = 0;
    let mut a = vec![1.0; 9];
    unsafe { dpotrf(b'X', 3, &mut a, 3, &mut info) };
    assert_eq!(info, -1);
    unsafe { dpotrf(b'L', -1, &mut a, 3, &mut info) };
    assert_eq!(info, -2);
    unsafe { dpotrf(b'L', 3, &mut a, 2, &mut info) };
    assert_eq!(info, -4);
    let mut ipiv = [0; 3];
    let mut b = vec![0.0; 3];
    unsafe { dgesv(3, 1, &mut a, 3, &mut ipiv, &mut b, 2, &mut info) };
    assert_eq!(info, -7);
    let (mut m, mut w, mut z, mut isuppz) = (0, vec![0.0; 3], vec![0.0; 9], vec![0; 6]);
    let (mut work, mut iwork) = (vec![0.0; 78], vec![0; 30]);
    unsafe {
        dsyevr(
            b'V',
            b'Q',
            b'U',
            3,
            &mut a,
            3,
            0.0,
            0.0,
            0,
            0,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            3,
            &mut isuppz,
            &mut work,
            78,
            &mut iwork,
            30,
            &mut info,
        )
    };
    assert_eq!(info, -2);
    unsafe {
        dsyevr(
            b'V',
            b'I',
            b'U',
            3,
            &mut a,
            3,
            0.0,
            0.0,
            2,
            4,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            3,
            &mut isuppz,
            &mut work,
            78,
            &mut iwork,
            30,
            &mut info,
        )
    };
    assert_eq!(info, -10, "iu > n");
    unsafe {
        dsyevr(
            b'V',
            b'A',
            b'U',
            3,
            &mut a,
            3,
            0.0,
            0.0,
            0,
            0,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            3,
            &mut isuppz,
            &mut work,
            10,
            &mut iwork,
            30,
            &mut info,
        )
    };
    assert_eq!(info, -18, "lwork below 26 n");
    let (mut s, mut u, mut vt) = (vec![0.0; 3], vec![0.0; 9], vec![0.0; 9]);
    unsafe {
        dgesdd(
            b'Z', 3, 3, &mut a, 3, &mut s, &mut u, 3, &mut vt, 3, &mut work, 78, &mut iwork,
            &mut info,
        )
    };
    assert_eq!(info, -1);
    unsafe {
        dgesvd(
            b'S', b'S', 3, 3, &mut a, 3, &mut s, &mut u, 3, &mut vt, 3, &mut work, 2, &mut info,
        )
    };
    assert_eq!(info, -13, "lwork below max(3 min + max, 5 min)");
}

#[test]
fn gesv_solves_random_systems_and_flags_exactly_singular_ones() {
    let mut rng = Rng(2);
    for n in 1..=10 {
        let ld = n + 1;
        let a = rng.fill(ld * n);
        let b = rng.fill(n * 2);
        let (mut f, mut x, mut ipiv, mut info) = (a.clone(), b.clone(), vec![0; n], -99);
        unsafe {
            dgesv(
                n as i32, 2, &mut f, ld as i32, &mut ipiv, &mut x, n as i32, &mut info,
            )
        };
        assert_eq!(info, 0);
        assert!(
            ipiv.iter()
                .enumerate()
                .all(|(j, &p)| p as usize > j && p as usize <= n)
        );
        let ax = product(b'N', b'N', n, 2, n, &a, ld, &x, n);
        assert!(max_abs_diff(&ax, &b) < 1e-9, "n = {n}");
    }
    let mut sing = vec![1.0, 2.0, 2.0, 4.0];
    let (mut ipiv, mut b, mut info) = (vec![0; 2], vec![1.0, 1.0], 0);
    unsafe { dgesv(2, 1, &mut sing, 2, &mut ipiv, &mut b, 2, &mut info) };
    assert_eq!(info, 2);
    assert_eq!(
        b,
        vec![1.0, 1.0],
        "no solution is written when U is singular"
    );
}

fn syevr_all(a: &[f64], n: usize, lda: usize, uplo: u8, jobz: u8) -> (Vec<f64>, Vec<f64>, i32) {
    let (mut m, mut w, mut z, mut isuppz, mut info) =
        (0, vec![0.0; n], vec![0.0; n * n], vec![0; 2 * n], 0);
    let (mut work, mut iwork) = (vec![0.0], vec![0]);
    let mut a = a.to_vec();
    unsafe {
        dsyevr(
            jobz,
            b'A',
            uplo,
            n as i32,
            &mut a,
            lda as i32,
            0.0,
            0.0,
            0,
            0,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            n as i32,
            &mut isuppz,
            &mut work,
            -1,
            &mut iwork,
            -1,
            &mut info,
        )
    };
    assert_eq!(info, 0);
    let (lwork, liwork) = (work[0] as usize, iwork[0] as usize);
    assert!(
        lwork >= 26 * n && liwork >= 10 * n,
        "workspace query gives LAPACK's minima"
    );
    work.resize(lwork, 0.0);
    iwork.resize(liwork, 0);
    unsafe {
        dsyevr(
            jobz,
            b'A',
            uplo,
            n as i32,
            &mut a,
            lda as i32,
            0.0,
            0.0,
            0,
            0,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            n as i32,
            &mut isuppz,
            &mut work,
            lwork as i32,
            &mut iwork,
            liwork as i32,
            &mut info,
        )
    };
    assert_eq!(m as usize, n);
    (w, z, info)
}

#[test]
fn syevr_reconstructs_random_symmetric_matrices_with_orthonormal_vectors() {
    let mut rng = Rng(4);
    for n in 1..=14 {
        let ld = n + 3;
        let r = rng.fill(ld * n);
        let mut a = vec![0.0; ld * n];
        for j in 0..n {
            for i in 0..n {
                a[j * ld + i] = r[j * ld + i] + r[i * ld + j];
            }
        }
        for &uplo in b"UL" {
            let (w, z, info) = syevr_all(&a, n, ld, uplo, b'V');
            assert_eq!(info, 0);
            assert!(w.windows(2).all(|p| p[0] <= p[1]), "ascending");
            let mut zl = z.clone();
            for (j, wj) in w.iter().enumerate() {
                zl[j * n..(j + 1) * n].iter_mut().for_each(|x| *x *= wj);
            }
            let rebuilt = product(b'N', b'T', n, n, n, &zl, n, &z, n);
            assert!(max_abs_diff(&rebuilt, &compact(&a, n, n, ld)) < 1e-12 * n as f64 * 10.0);
            let ztz = product(b'T', b'N', n, n, n, &z, n, &z, n);
            let eye: Vec<f64> = (0..n * n)
                .map(|k| if k % (n + 1) == 0 { 1.0 } else { 0.0 })
                .collect();
            assert!(max_abs_diff(&ztz, &eye) < 1e-12 * n as f64 * 10.0);
            let (w_only, _, _) = syevr_all(&a, n, ld, uplo, b'N');
            assert!(max_abs_diff(&w, &w_only) < 1e-12);
        }
    }
}

#[test]
fn gesdd_and_gesvd_reconstruct_square_tall_and_wide_matrices() {
    let mut rng = Rng(5);
    for &(m, n) in &[(1, 1), (4, 4), (9, 9), (7, 3), (3, 7), (12, 5), (5, 12)] {
        let lda = m + 2;
        let a = rng.fill(lda * n);
        let k = m.min(n);
        for &job in b"SAO" {
            for driver in ["gesdd", "gesvd"] {
                if driver == "gesvd" && job == b'O' {
                    continue;
                }
                let ucols = if job == b'A' { m } else { k };
                let vrows = if job == b'A' { n } else { k };
                let (mut f, mut s, mut u, mut vt) =
                    (a.clone(), vec![0.0; k], vec![0.0; m * m], vec![0.0; n * n]);
                let (mut work, mut iwork, mut info) = (vec![0.0], vec![0; 8 * k], 0);
                let ldvt = vrows.max(1) as i32;
                let call = |f: &mut [f64],
                            s: &mut [f64],
                            u: &mut [f64],
                            vt: &mut [f64],
                            work: &mut [f64],
                            lwork: i32,
                            iwork: &mut [i32],
                            info: &mut i32| unsafe {
                    if driver == "gesdd" {
                        dgesdd(
                            job, m as i32, n as i32, f, lda as i32, s, u, m as i32, vt, ldvt, work,
                            lwork, iwork, info,
                        )
                    } else {
                        dgesvd(
                            job, job, m as i32, n as i32, f, lda as i32, s, u, m as i32, vt, ldvt,
                            work, lwork, info,
                        )
                    }
                };
                call(
                    &mut f, &mut s, &mut u, &mut vt, &mut work, -1, &mut iwork, &mut info,
                );
                assert_eq!(info, 0);
                let lwork = work[0] as usize;
                work.resize(lwork, 0.0);
                call(
                    &mut f,
                    &mut s,
                    &mut u,
                    &mut vt,
                    &mut work,
                    lwork as i32,
                    &mut iwork,
                    &mut info,
                );
                assert_eq!(info, 0);
                assert!(s.windows(2).all(|p| p[0] >= p[1]) && s.iter().all(|&x| x >= 0.0));
                // jobz = O puts U (m ≥ n) or Vᵀ (m < n) in A.
                let (uf, ldu) = if job == b'O' && m >= n {
                    (f.clone(), lda)
                } else {
                    (u.clone(), m)
                };
                let (vf, ldv) = if job == b'O' && m < n {
                    (f.clone(), lda)
                } else {
                    (vt.clone(), vrows)
                };
                // A = U[:, :k] Σ Vᵀ[:k, :]
                let mut us = vec![0.0; m * k];
                for j in 0..k {
                    for i in 0..m {
                        us[j * m + i] = uf[j * ldu + i] * s[j];
                    }
                }
                let rebuilt = product(b'N', b'N', m, n, k, &us, m, &vf, ldv);
                let err = max_abs_diff(&rebuilt, &compact(&a, m, n, lda));
                assert!(
                    err < 1e-12 * (m * n) as f64,
                    "{driver} {} {m}×{n}: {err}",
                    job as char
                );
                if job == b'A' {
                    let utu = product(b'T', b'N', ucols, ucols, m, &u, m, &u, m);
                    let vvt = product(b'N', b'T', vrows, vrows, n, &vt, vrows, &vt, vrows);
                    for (g, d) in [(utu, ucols), (vvt, vrows)] {
                        let eye: Vec<f64> = (0..d * d)
                            .map(|q| if q % (d + 1) == 0 { 1.0 } else { 0.0 })
                            .collect();
                        assert!(
                            max_abs_diff(&g, &eye) < 1e-12 * d as f64 * 10.0,
                            "full basis orthonormal"
                        );
                    }
                }
            }
        }
    }
}

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/scipy.json")).expect("fixture parses")
}

fn data(v: &Value) -> Vec<f64> {
    v["data"]
        .as_array()
        .expect("data")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn list(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("list")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn rows(v: &Value) -> usize {
    v["rows"].as_u64().expect("rows") as usize
}

#[test]
fn cholesky_and_lu_agree_with_scipy_lapack() {
    let fx = fixture();
    let case = &fx["potrf_spd"];
    let n = rows(&case["a"]);
    let mut a = data(&case["a"]);
    let mut info = -1;
    unsafe { dpotrf(b'L', n as i32, &mut a, n as i32, &mut info) };
    assert_eq!(info, case["info"].as_i64().expect("info") as i32);
    let l: Vec<f64> = (0..n * n)
        .map(|q| if q % n >= q / n { a[q] } else { 0.0 })
        .collect();
    assert!(max_abs_diff(&l, &data(&case["l"])) < 1e-12);

    let case = &fx["potrf_indefinite"];
    let n = rows(&case["a"]);
    unsafe { dpotrf(b'L', n as i32, &mut data(&case["a"]), n as i32, &mut info) };
    assert_eq!(info as i64, case["info"].as_i64().expect("info"));

    let case = &fx["gesv"];
    let n = rows(&case["a"]);
    let (mut a, mut b, mut ipiv) = (data(&case["a"]), data(&case["b"]), vec![0; n]);
    unsafe {
        dgesv(
            n as i32, 2, &mut a, n as i32, &mut ipiv, &mut b, n as i32, &mut info,
        )
    };
    assert_eq!(info, 0);
    let want_piv: Vec<i32> = list(&case["ipiv"]).into_iter().map(|p| p as i32).collect();
    assert_eq!(ipiv, want_piv, "same pivot sequence as LAPACK's dgetrf");
    assert!(max_abs_diff(&a, &data(&case["lu"])) < 1e-12);
    assert!(max_abs_diff(&b, &data(&case["x"])) < 1e-12);

    let case = &fx["gesv_singular"];
    let n = rows(&case["a"]);
    let (mut a, mut b, mut ipiv) = (data(&case["a"]), vec![1.0; n], vec![0; n]);
    unsafe {
        dgesv(
            n as i32, 1, &mut a, n as i32, &mut ipiv, &mut b, n as i32, &mut info,
        )
    };
    assert_eq!(info as i64, case["info"].as_i64().expect("info"));
}

#[test]
fn eigen_and_singular_values_agree_with_scipy_lapack() {
    let fx = fixture();
    let case = &fx["syevr"];
    let n = rows(&case["a"]);
    let (w, z, info) = syevr_all(&data(&case["a"]), n, n, b'U', b'V');
    assert_eq!(info, 0);
    assert!(max_abs_diff(&w, &list(&case["w"])) < 1e-12);
    // Eigenvectors agree up to sign.
    let zs = data(&case["z"]);
    for j in 0..n {
        let dot: f64 = (0..n).map(|i| z[j * n + i] * zs[j * n + i]).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-10, "vector {j}");
    }
    // Index and value ranges select the same eigenvalues as LAPACK.
    let a = data(&case["a"]);
    for (range, (vl, vu, il, iu), key) in [
        (b'I', (0.0, 0.0, 3, 5), "syevr_index_3_5"),
        (b'V', (-1.0, 2.5, 0, 0), "syevr_value_m1_2p5"),
    ] {
        let (mut m, mut w, mut zz, mut isuppz, mut info) =
            (0, vec![0.0; n], vec![0.0; n * n], vec![0; 2 * n], 0);
        let (mut work, mut iwork) = (vec![0.0; 26 * n], vec![0; 10 * n]);
        unsafe {
            dsyevr(
                b'N',
                range,
                b'L',
                n as i32,
                &mut a.clone(),
                n as i32,
                vl,
                vu,
                il,
                iu,
                -1.0,
                &mut m,
                &mut w,
                &mut zz,
                n as i32,
                &mut isuppz,
                &mut work,
                26 * n as i32,
                &mut iwork,
                10 * n as i32,
                &mut info,
            )
        };
        assert_eq!(info, 0);
        assert!(
            max_abs_diff(&w[..m as usize], &list(&fx[key]["w"])) < 1e-12,
            "{key}"
        );
        assert_eq!(m as usize, list(&fx[key]["w"]).len());
    }
    for key in ["gesdd_square", "gesdd_tall", "gesdd_wide", "gesvd_rank3"] {
        let case = &fx[key];
        let (m, n) = (
            rows(&case["a"]),
            case["a"]["cols"].as_u64().expect("cols") as usize,
        );
        let k = m.min(n);
        let (mut a, mut s, mut u, mut vt) = (
            data(&case["a"]),
            vec![0.0; k],
            vec![0.0; m * k],
            vec![0.0; k * n],
        );
        let (mut work, mut iwork, mut info) =
            (vec![0.0; 4 * k * k + 7 * k + m + n], vec![0; 8 * k], 0);
        let lwork = work.len() as i32;
        unsafe {
            dgesdd(
                b'S', m as i32, n as i32, &mut a, m as i32, &mut s, &mut u, m as i32, &mut vt,
                k as i32, &mut work, lwork, &mut iwork, &mut info,
            )
        };
        assert_eq!(info, 0);
        assert!(max_abs_diff(&s, &list(&case["s"])) < 1e-12, "{key}");
    }
}

#[test]
fn single_precision_routines_exist_and_work() {
    let mut a: Vec<f32> = vec![4.0, 1.0, 1.0, 3.0];
    let mut info = 0;
    unsafe { spotrf(b'L', 2, &mut a, 2, &mut info) };
    assert_eq!(info, 0);
    assert!((a[0] - 2.0).abs() < 1e-6);
    let (mut m, mut w, mut z, mut isuppz) = (0, vec![0f32; 2], vec![0f32; 4], vec![0; 4]);
    let (mut work, mut iwork) = (vec![0f32; 52], vec![0; 20]);
    let mut s = vec![2f32, 1.0, 1.0, 2.0];
    unsafe {
        ssyevr(
            b'V',
            b'A',
            b'U',
            2,
            &mut s,
            2,
            0.0,
            0.0,
            0,
            0,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            2,
            &mut isuppz,
            &mut work,
            52,
            &mut iwork,
            20,
            &mut info,
        )
    };
    assert_eq!(info, 0);
    assert!((w[0] - 1.0).abs() < 1e-6 && (w[1] - 3.0).abs() < 1e-6);
}

#[test]
fn non_finite_input_gives_nan_results_with_info_zero_never_a_failure_code() {
    // clarabel panics on info ≠ 0 from syevr and gesdd; NaN results let it stop cleanly.
    let mut a = vec![1.0, f64::NAN, f64::NAN, 2.0];
    let (mut m, mut w, mut z, mut isuppz, mut info) =
        (0, vec![0.0; 2], vec![0.0; 4], vec![0; 4], -7);
    let (mut work, mut iwork) = (vec![0.0; 52], vec![0; 20]);
    unsafe {
        dsyevr(
            b'N',
            b'A',
            b'U',
            2,
            &mut a,
            2,
            0.0,
            0.0,
            0,
            0,
            -1.0,
            &mut m,
            &mut w,
            &mut z,
            2,
            &mut isuppz,
            &mut work,
            52,
            &mut iwork,
            20,
            &mut info,
        )
    };
    assert_eq!(info, 0);
    assert!(w.iter().all(|x| x.is_nan()));
    let (mut s, mut u, mut vt) = (vec![0.0; 2], vec![0.0; 4], vec![0.0; 4]);
    let mut a = vec![1.0, f64::INFINITY, 0.0, 2.0];
    let mut work = vec![0.0; 64];
    let mut iwork = vec![0; 16];
    unsafe {
        dgesdd(
            b'S', 2, 2, &mut a, 2, &mut s, &mut u, 2, &mut vt, 2, &mut work, 64, &mut iwork,
            &mut info,
        )
    };
    assert_eq!(info, 0);
    assert!(s.iter().all(|x| x.is_nan()));
}

#[test]
fn empty_systems_return_at_once() {
    let mut info = -1;
    let (mut a, mut b) = (vec![0.0; 1], vec![0.0; 1]);
    unsafe { dpotrs(b'L', 0, 3, &a, 1, &mut b, 1, &mut info) };
    assert_eq!(info, 0);
    let mut ipiv = vec![0; 1];
    unsafe { dgesv(0, 3, &mut a, 1, &mut ipiv, &mut b, 1, &mut info) };
    assert_eq!(info, 0);
}

/// The eigenvalues-only path (clarabel's step lengths) agrees with the eigenvector path on
/// matrices that stress an eigenvalue iteration: zero, scaled identities (every
/// eigenvalue repeated), already diagonal or tridiagonal, graded over 20 orders of magnitude,
/// nearly rank-one, and random ones up to the size of the largest LMI block (n = 40).
#[test]
fn syevr_eigenvalues_only_agree_with_the_vector_path_on_structured_matrices() {
    let mut rng = Rng(11);
    let mut cases: Vec<(String, usize, Vec<f64>)> = Vec::new();
    for n in [1, 2, 3, 9, 20, 40] {
        let r = rng.fill(n * n);
        let sym = |f: &dyn Fn(usize, usize) -> f64| -> Vec<f64> {
            (0..n * n).map(|k| f(k % n, k / n)).collect()
        };
        cases.push((format!("zero {n}"), n, vec![0.0; n * n]));
        cases.push((
            format!("3·I {n}"),
            n,
            sym(&|i, j| if i == j { 3.0 } else { 0.0 }),
        ));
        cases.push((
            format!("diagonal {n}"),
            n,
            sym(&|i, j| if i == j { r[i] - 0.5 } else { 0.0 }),
        ));
        cases.push((
            format!("tridiagonal {n}"),
            n,
            sym(&|i, j| match i.abs_diff(j) {
                0 => 2.0,
                1 => -1.0,
                _ => 0.0,
            }),
        ));
        cases.push((
            format!("graded {n}"),
            n,
            sym(&|i, j| {
                let s = |k: usize| 10f64.powf(10.0 - 20.0 * k as f64 / n.max(2) as f64);
                (r[i.min(j) * n + i.max(j)] - 0.5) * s(i) * s(j)
            }),
        ));
        cases.push((
            format!("nearly rank one {n}"),
            n,
            sym(&|i, j| r[i] * r[j] + if i == j { 1e-13 } else { 0.0 }),
        ));
        cases.push((
            format!("random {n}"),
            n,
            sym(&|i, j| r[i.min(j) * n + i.max(j)] - 0.5),
        ));
    }
    for (what, n, a) in cases {
        for &uplo in b"UL" {
            let (w, _, info) = syevr_all(&a, n, n, uplo, b'V');
            let (w_only, _, info_only) = syevr_all(&a, n, n, uplo, b'N');
            assert_eq!((info, info_only), (0, 0), "{what}");
            assert!(w_only.windows(2).all(|p| p[0] <= p[1]), "{what}: ascending");
            let norm = a
                .iter()
                .map(|x| x.abs())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE);
            let err = max_abs_diff(&w, &w_only);
            assert!(
                err <= 1e-13 * norm * n as f64,
                "{what}: {err:e} against ‖A‖ {norm:e}"
            );
        }
    }
}
