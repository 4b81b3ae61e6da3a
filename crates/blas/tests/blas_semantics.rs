//! The BLAS subset against a naive triple loop (every `trans` combination, padded leading
//! dimensions, strided and reversed vectors) and against values computed by SciPy's BLAS
//! (`scripts/make_linalg_fixtures.py`).

#![allow(clippy::too_many_arguments, clippy::needless_range_loop)]

use blas::*;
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

/// Element (i, j) of op(X) where X is stored column-major with leading dimension `ld`.
fn op_at(x: &[f64], ld: usize, trans: u8, i: usize, j: usize) -> f64 {
    if trans == b'N' {
        x[j * ld + i]
    } else {
        x[i * ld + j]
    }
}

#[test]
fn gemm_matches_naive_product_for_every_trans_and_padded_leading_dimensions() {
    let mut rng = Rng(7);
    let (m, n, k) = (9, 7, 8);
    for &ta in b"NTnc" {
        for &tb in b"NTtC" {
            let ta_n = ta.eq_ignore_ascii_case(&b'N');
            let tb_n = tb.eq_ignore_ascii_case(&b'N');
            let (ar, ac) = if ta_n { (m, k) } else { (k, m) };
            let (br, bc) = if tb_n { (k, n) } else { (n, k) };
            let (lda, ldb, ldc) = (ar + 3, br + 1, m + 5);
            let a = rng.fill(lda * ac);
            let b = rng.fill(ldb * bc);
            let c0 = rng.fill(ldc * n);
            let (alpha, beta) = (0.75, -1.25);
            let mut c = c0.clone();
            unsafe {
                dgemm(
                    ta, tb, m as i32, n as i32, k as i32, alpha, &a, lda as i32, &b, ldb as i32,
                    beta, &mut c, ldc as i32,
                );
            }
            let (tan, tbn) = (
                if ta_n { b'N' } else { b'T' },
                if tb_n { b'N' } else { b'T' },
            );
            for j in 0..n {
                for i in 0..ldc {
                    let got = c[j * ldc + i];
                    if i >= m {
                        assert_eq!(got, c0[j * ldc + i], "padding row {i} of C was written");
                        continue;
                    }
                    let mut want = beta * c0[j * ldc + i];
                    for p in 0..k {
                        want += alpha * op_at(&a, lda, tan, i, p) * op_at(&b, ldb, tbn, p, j);
                    }
                    assert!(
                        (got - want).abs() < 1e-13,
                        "{}{} ({i},{j}): {got} vs {want}",
                        ta as char,
                        tb as char
                    );
                }
            }
        }
    }
}

/// The textbook loops of `dgemm` in the order the kernel documents: for op(A) = A,
/// C(i, j) += (α B(p, j)) A(i, p) for p in order, skipping α B(p, j) = 0; for op(A) = Aᵀ,
/// C(i, j) += α (Σ_p A(p, i) op(B)(p, j)) summed left to right from zero.
fn textbook_gemm(
    ta: u8,
    tb: u8,
    (m, n, k): (usize, usize, usize),
    alpha: f64,
    a: &[f64],
    lda: usize,
    b: &[f64],
    ldb: usize,
    beta: f64,
    c: &mut [f64],
    ldc: usize,
) {
    for j in 0..n {
        for i in 0..m {
            let cij = &mut c[j * ldc + i];
            *cij = if beta == 0.0 { 0.0 } else { *cij * beta };
        }
        if k == 0 || alpha == 0.0 {
            continue;
        }
        if ta == b'N' {
            for p in 0..k {
                let t = alpha * op_at(b, ldb, tb, p, j);
                if t != 0.0 {
                    for i in 0..m {
                        c[j * ldc + i] += t * a[p * lda + i];
                    }
                }
            }
        } else {
            for i in 0..m {
                let mut acc = 0.0;
                for p in 0..k {
                    acc += a[i * lda + p] * op_at(b, ldb, tb, p, j);
                }
                c[j * ldc + i] += alpha * acc;
            }
        }
    }
}

/// The kernel schedules its work in blocks of four (columns of A, dot products); each
/// element of C must still get the textbook loops' operations in their order, to the bit —
/// the cross-target determinism of the solver path rests on it. Sizes around the block
/// width, B with exact zeros (skipped terms) and signed zeros in C.
#[test]
fn gemm_is_bit_identical_to_the_textbook_loops_for_every_size_around_its_blocking() {
    let mut rng = Rng(11);
    for &(ta, tb) in &[(b'N', b'N'), (b'N', b'T'), (b'T', b'N'), (b'T', b'T')] {
        for m in [1, 3, 4, 5, 8, 9, 13] {
            for k in [1, 2, 4, 5, 7, 8, 9, 12] {
                let n = 3;
                let (ar, ac) = if ta == b'N' { (m, k) } else { (k, m) };
                let (br, bc) = if tb == b'N' { (k, n) } else { (n, k) };
                let (lda, ldb, ldc) = (ar + 1, br + 2, m + 1);
                let a: Vec<f64> = rng.fill(lda * ac).iter().map(|x| x * 1e3).collect();
                let b: Vec<f64> = rng
                    .fill(ldb * bc)
                    .into_iter()
                    .map(|x| if x.abs() < 0.3 { 0.0 } else { x })
                    .collect();
                let c0: Vec<f64> = rng
                    .fill(ldc * n)
                    .into_iter()
                    .map(|x| if x.abs() < 0.2 { -0.0 } else { x })
                    .collect();
                for (alpha, beta) in [(1.0, 0.0), (0.7, 1.0), (-1.3, 0.5)] {
                    let mut got = c0.clone();
                    let mut want = c0.clone();
                    unsafe {
                        dgemm(
                            ta, tb, m as i32, n as i32, k as i32, alpha, &a, lda as i32, &b,
                            ldb as i32, beta, &mut got, ldc as i32,
                        );
                    }
                    textbook_gemm(
                        ta,
                        tb,
                        (m, n, k),
                        alpha,
                        &a,
                        lda,
                        &b,
                        ldb,
                        beta,
                        &mut want,
                        ldc,
                    );
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        bits(&got),
                        bits(&want),
                        "{}{} m={m} k={k} α={alpha} β={beta}",
                        ta as char,
                        tb as char
                    );
                }
            }
        }
    }
}

#[test]
fn gemm_with_beta_zero_does_not_read_c_and_alpha_zero_only_scales() {
    let a = [1.0, 2.0, 3.0, 4.0];
    let b = [1.0, 0.0, 0.0, 1.0];
    let mut c = [f64::NAN; 4];
    unsafe { dgemm(b'N', b'N', 2, 2, 2, 1.0, &a, 2, &b, 2, 0.0, &mut c, 2) };
    assert_eq!(c, a);
    let mut c = [1.0, 2.0, 3.0, 4.0];
    unsafe { dgemm(b'N', b'N', 2, 2, 2, 0.0, &a, 2, &b, 2, 2.0, &mut c, 2) };
    assert_eq!(c, [2.0, 4.0, 6.0, 8.0]);
    // k = 0: C := beta C.
    let mut c = [1.0, 2.0, 3.0, 4.0];
    unsafe { dgemm(b'N', b'N', 2, 2, 0, 1.0, &[], 2, &[], 1, -1.0, &mut c, 2) };
    assert_eq!(c, [-1.0, -2.0, -3.0, -4.0]);
}

#[test]
fn sgemm_single_precision_agrees_with_naive_product() {
    let mut rng = Rng(11);
    let (m, n, k) = (6, 6, 6);
    let a: Vec<f32> = rng.fill(m * k).into_iter().map(|x| x as f32).collect();
    let b: Vec<f32> = rng.fill(k * n).into_iter().map(|x| x as f32).collect();
    let mut c = vec![0f32; m * n];
    unsafe { sgemm(b'T', b'N', 6, 6, 6, 1.0, &a, 6, &b, 6, 0.0, &mut c, 6) };
    for j in 0..n {
        for i in 0..m {
            let want: f32 = (0..k).map(|p| a[i * k + p] * b[j * k + p]).sum();
            assert!((c[j * m + i] - want).abs() < 1e-5);
        }
    }
}

#[test]
#[should_panic(expected = "parameter number 8")]
fn gemm_with_too_small_lda_is_an_illegal_argument() {
    let mut c = [0.0; 4];
    unsafe {
        dgemm(
            b'N', b'N', 2, 2, 2, 1.0, &[0.0; 4], 1, &[0.0; 4], 2, 0.0, &mut c, 2,
        )
    };
}

#[test]
fn gemv_and_symv_honour_increments_including_negative_ones() {
    let mut rng = Rng(3);
    let (m, n, lda) = (5, 4, 7);
    let a = rng.fill(lda * n);
    let x = rng.fill(2 * m);
    for &(trans, len_x, len_y) in &[(b'N', n, m), (b'T', m, n)] {
        for &(incx, incy) in &[(1, 1), (2, 3), (-2, -1)] {
            let y0 = rng.fill(3 * len_y);
            let mut y = y0.clone();
            unsafe {
                dgemv(
                    trans, m as i32, n as i32, 1.5, &a, lda as i32, &x, incx, 0.5, &mut y, incy,
                )
            };
            let at = |v: &[f64], i: usize, len: usize, inc: i32| {
                let s = inc.unsigned_abs() as usize;
                if inc > 0 {
                    v[i * s]
                } else {
                    v[(len - 1 - i) * s]
                }
            };
            let idx = |i: usize, len: usize, inc: i32| {
                let s = inc.unsigned_abs() as usize;
                if inc > 0 { i * s } else { (len - 1 - i) * s }
            };
            for i in 0..len_y {
                let mut want = 0.5 * at(&y0, i, len_y, incy);
                for j in 0..len_x {
                    let aij = if trans == b'N' {
                        a[j * lda + i]
                    } else {
                        a[i * lda + j]
                    };
                    want += 1.5 * aij * at(&x, j, len_x, incx);
                }
                let got = y[idx(i, len_y, incy)];
                assert!(
                    (got - want).abs() < 1e-13,
                    "{} inc ({incx},{incy}) row {i}",
                    trans as char
                );
            }
        }
    }
    // symv reads only the named triangle: garbage in the other must not matter.
    let n = 4;
    let sym = [
        4.0, 1.0, 2.0, 0.5, 1.0, 3.0, -1.0, 0.0, 2.0, -1.0, 5.0, 1.5, 0.5, 0.0, 1.5, 2.0,
    ];
    let xs = [1.0, -2.0, 0.5, 3.0];
    let mut want = [0.0; 4];
    for i in 0..n {
        want[i] = (0..n).map(|j| sym[j * n + i] * xs[j]).sum();
    }
    for &uplo in b"UL" {
        let mut stored = sym;
        for j in 0..n {
            for i in 0..n {
                let outside = if uplo == b'U' { i > j } else { i < j };
                if outside {
                    stored[j * n + i] = f64::NAN;
                }
            }
        }
        let mut y = [0.0; 4];
        unsafe { dsymv(uplo, 4, 1.0, &stored, 4, &xs, 1, 0.0, &mut y, 1) };
        for i in 0..n {
            assert!((y[i] - want[i]).abs() < 1e-14);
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

fn dims(v: &Value, key: &str) -> i32 {
    v[key].as_i64().expect("dimension") as i32
}

#[test]
fn gemm_agrees_with_scipy_blas_fixture() {
    for case in fixture()["gemm"].as_array().expect("cases") {
        let ta = case["transa"].as_str().expect("transa").as_bytes()[0];
        let tb = case["transb"].as_str().expect("transb").as_bytes()[0];
        let (m, n, k) = (dims(case, "m"), dims(case, "n"), dims(case, "k"));
        let lda = dims(&case["a"], "rows");
        let ldb = dims(&case["b"], "rows");
        let mut c = data(&case["c"]);
        let alpha = case["alpha"].as_f64().expect("alpha");
        let beta = case["beta"].as_f64().expect("beta");
        unsafe {
            dgemm(
                ta,
                tb,
                m,
                n,
                k,
                alpha,
                &data(&case["a"]),
                lda,
                &data(&case["b"]),
                ldb,
                beta,
                &mut c,
                m,
            )
        };
        for (got, want) in c.iter().zip(data(&case["expected"])) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }
}

#[test]
fn syrk_and_syr2k_update_only_their_triangle_and_agree_with_scipy() {
    for case in fixture()["syrk"].as_array().expect("cases") {
        let trans = case["trans"].as_str().expect("trans").as_bytes()[0];
        let (n, k) = (dims(case, "n"), dims(case, "k"));
        let lda = dims(&case["a"], "rows");
        let (alpha, beta) = (
            case["alpha"].as_f64().expect("a"),
            case["beta"].as_f64().expect("b"),
        );
        let (a, b, c0) = (data(&case["a"]), data(&case["b"]), data(&case["c"]));
        let nu = n as usize;
        for &uplo in b"UL" {
            let mut c = c0.clone();
            unsafe { dsyrk(uplo, trans, n, k, alpha, &a, lda, beta, &mut c, n) };
            let mut c2 = c0.clone();
            unsafe { dsyr2k(uplo, trans, n, k, alpha, &a, lda, &b, lda, beta, &mut c2, n) };
            for (out, want) in [(&c, data(&case["syrk"])), (&c2, data(&case["syr2k"]))] {
                for j in 0..nu {
                    for i in 0..nu {
                        let inside = if uplo == b'U' { i <= j } else { i >= j };
                        let got = out[j * nu + i];
                        if inside {
                            assert!((got - want[j * nu + i]).abs() < 1e-12);
                        } else {
                            assert_eq!(got, c0[j * nu + i], "other triangle touched");
                        }
                    }
                }
            }
        }
    }
}

/// `dsyrk` computes only its triangle of op(A) op(A)ᵀ; each entry must be the bits of the
/// whole product's (the textbook loops), then α·that + β·C.
#[test]
fn syrk_triangle_is_bit_identical_to_the_whole_products() {
    let mut rng = Rng(23);
    for &trans in b"NT" {
        for &uplo in b"UL" {
            for (n, k) in [(1, 3), (5, 4), (9, 9), (8, 13)] {
                let (rows, cols) = if trans == b'N' { (n, k) } else { (k, n) };
                let lda = rows + 2;
                let a: Vec<f64> = rng
                    .fill(lda * cols)
                    .into_iter()
                    .map(|x| if x.abs() < 0.25 { 0.0 } else { x })
                    .collect();
                let ldc = n + 1;
                let c0 = rng.fill(ldc * n);
                let (alpha, beta) = (0.6, -1.1);
                let mut got = c0.clone();
                unsafe {
                    dsyrk(
                        uplo, trans, n as i32, k as i32, alpha, &a, lda as i32, beta, &mut got,
                        ldc as i32,
                    );
                }
                let mut prod = vec![0.0; n * n];
                let (ta, tb) = if trans == b'N' {
                    (b'N', b'T')
                } else {
                    (b'T', b'N')
                };
                textbook_gemm(ta, tb, (n, n, k), 1.0, &a, lda, &a, lda, 0.0, &mut prod, n);
                for j in 0..n {
                    for i in 0..ldc {
                        let in_triangle = i < n && if uplo == b'U' { i <= j } else { i >= j };
                        let want = if in_triangle {
                            alpha * prod[j * n + i] + beta * c0[j * ldc + i]
                        } else {
                            c0[j * ldc + i]
                        };
                        assert_eq!(
                            got[j * ldc + i].to_bits(),
                            want.to_bits(),
                            "{}{} n={n} k={k} ({i},{j})",
                            trans as char,
                            uplo as char
                        );
                    }
                }
            }
        }
    }
}
