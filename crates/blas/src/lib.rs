//! Pure-Rust replacement for the subset of the crates.io [`blas`](https://docs.rs/blas/0.22)
//! wrapper that clarabel's `sdp` feature calls: `?gemm`, `?gemv`, `?symv`, `?syrk`, `?syr2k`
//! for `f32` and `f64`.
//!
//! The functions keep the wrapper's names, argument order and Fortran semantics: column-major
//! storage with explicit leading dimensions, `trans` in `N`/`T`/`C` (either case; `C` equals `T`
//! for real data), `uplo` in `U`/`L`, increments for vectors (negative increments walk the
//! vector backwards, as in reference BLAS), `beta = 0` meaning the output is not read (NaN
//! in it does not propagate), and only the `uplo` triangle of a symmetric matrix read or
//! written. An illegal argument panics with the reference BLAS `xerbla` message, which is what
//! a Fortran BLAS does (it stops the program); clarabel never passes one.
//!
//! The kernels are plain loops ordered for column-major access (axpy on contiguous columns
//! for `op(A) = A`, dot products of contiguous columns for `op(A) = Aᵀ`). They do not go
//! through nalgebra's strided matrix views: in nalgebra 0.35 a product whose left factor has
//! a row stride other than 1 (a transposed view) reads past its column, which the standard
//! library's debug precondition checks catch as undefined behaviour.
//!
//! The functions are `unsafe` only to keep the wrapper's signatures (callers wrap them in
//! `unsafe` blocks); they contain no unsafe code and are memory-safe for any input.

#![allow(clippy::too_many_arguments)]

use nalgebra::RealField;

/// `op(A)` of a BLAS routine.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Trans {
    No,
    Yes,
}

/// Which triangle of a symmetric matrix is stored.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Uplo {
    Upper,
    Lower,
}

fn parse_trans(c: u8) -> Option<Trans> {
    match c.to_ascii_uppercase() {
        b'N' => Some(Trans::No),
        b'T' | b'C' => Some(Trans::Yes),
        _ => None,
    }
}

fn parse_uplo(c: u8) -> Option<Uplo> {
    match c.to_ascii_uppercase() {
        b'U' => Some(Uplo::Upper),
        b'L' => Some(Uplo::Lower),
        _ => None,
    }
}

/// Reference BLAS reports an illegal argument through `xerbla` and stops; we panic with the
/// same message.
fn xerbla(name: &str, arg: usize) -> ! {
    panic!(" ** On entry to {name} parameter number {arg} had an illegal value")
}

/// Minimum slice length holding an `rows × cols` column-major matrix with leading dimension `ld`.
fn needed_len(rows: usize, cols: usize, ld: usize) -> usize {
    if rows == 0 || cols == 0 {
        0
    } else {
        (cols - 1) * ld + rows
    }
}

/// Number of elements a strided vector of length `n` spans.
fn vector_span(n: usize, inc: i32) -> usize {
    if n == 0 {
        0
    } else {
        (n - 1) * inc.unsigned_abs() as usize + 1
    }
}

/// Index of logical element `i` of a strided vector (reference BLAS convention for negative
/// increments: the vector starts at the far end of the slice).
fn vector_index(i: usize, n: usize, inc: i32) -> usize {
    let step = inc.unsigned_abs() as usize;
    if inc >= 0 {
        i * step
    } else {
        (n - 1 - i) * step
    }
}

fn to_usize(name: &str, arg: usize, v: i32) -> usize {
    usize::try_from(v).unwrap_or_else(|_| xerbla(name, arg))
}

/// C := α op(A) op(B) + β C, with C m × n and op(A) m × k.
fn gemm<T: RealField + Copy>(
    name: &str,
    transa: u8,
    transb: u8,
    m: i32,
    n: i32,
    k: i32,
    alpha: T,
    a: &[T],
    lda: i32,
    b: &[T],
    ldb: i32,
    beta: T,
    c: &mut [T],
    ldc: i32,
) {
    let ta = parse_trans(transa).unwrap_or_else(|| xerbla(name, 1));
    let tb = parse_trans(transb).unwrap_or_else(|| xerbla(name, 2));
    let m = to_usize(name, 3, m);
    let n = to_usize(name, 4, n);
    let k = to_usize(name, 5, k);
    let (a_rows, a_cols) = if ta == Trans::No { (m, k) } else { (k, m) };
    let (b_rows, b_cols) = if tb == Trans::No { (k, n) } else { (n, k) };
    let lda = to_usize(name, 8, lda);
    let ldb = to_usize(name, 10, ldb);
    let ldc = to_usize(name, 13, ldc);
    if lda < a_rows.max(1) || a.len() < needed_len(a_rows, a_cols, lda) {
        xerbla(name, 8);
    }
    if ldb < b_rows.max(1) || b.len() < needed_len(b_rows, b_cols, ldb) {
        xerbla(name, 10);
    }
    if ldc < m.max(1) || c.len() < needed_len(m, n, ldc) {
        xerbla(name, 13);
    }
    if m == 0 || n == 0 {
        return;
    }
    product_into(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

/// The product kernel behind `?gemm`, `?syrk` and `?syr2k`, with arguments already checked:
/// C := α op(A) op(B) + β C over the m × n block of `c`.
fn product_into<T: RealField + Copy>(
    ta: Trans,
    tb: Trans,
    m: usize,
    n: usize,
    k: usize,
    alpha: T,
    a: &[T],
    lda: usize,
    b: &[T],
    ldb: usize,
    beta: T,
    c: &mut [T],
    ldc: usize,
) {
    for j in 0..n {
        let cj = &mut c[j * ldc..j * ldc + m];
        scale(cj, beta);
        if k == 0 || alpha == T::zero() {
            continue;
        }
        match (ta, tb) {
            // C[:, j] += α A[:, p] B(p, j): axpy on contiguous columns.
            (Trans::No, _) => {
                for p in 0..k {
                    let bpj = if tb == Trans::No {
                        b[j * ldb + p]
                    } else {
                        b[p * ldb + j]
                    };
                    let t = alpha * bpj;
                    if t != T::zero() {
                        let ap = &a[p * lda..p * lda + m];
                        cj.iter_mut().zip(ap).for_each(|(ci, &x)| *ci += t * x);
                    }
                }
            }
            // C(i, j) += α A[:, i] · B[:, j]: dot products of contiguous columns.
            (Trans::Yes, Trans::No) => {
                let bj = &b[j * ldb..j * ldb + k];
                for (i, ci) in cj.iter_mut().enumerate() {
                    let ai = &a[i * lda..i * lda + k];
                    let acc = ai
                        .iter()
                        .zip(bj)
                        .fold(T::zero(), |acc, (&x, &y)| acc + x * y);
                    *ci += alpha * acc;
                }
            }
            // C(i, j) += α Σ_p A(p, i) B(j, p).
            (Trans::Yes, Trans::Yes) => {
                for (i, ci) in cj.iter_mut().enumerate() {
                    let ai = &a[i * lda..i * lda + k];
                    let acc = ai
                        .iter()
                        .enumerate()
                        .fold(T::zero(), |acc, (p, &x)| acc + x * b[p * ldb + j]);
                    *ci += alpha * acc;
                }
            }
        }
    }
}

/// x := β x, with β = 0 overwriting (not reading) x, as BLAS does.
fn scale<T: RealField + Copy>(x: &mut [T], beta: T) {
    if beta == T::zero() {
        x.fill(T::zero());
    } else if beta != T::one() {
        x.iter_mut().for_each(|v| *v *= beta);
    }
}

/// y := α op(A) x + β y, with A m × n.
fn gemv<T: RealField + Copy>(
    name: &str,
    trans: u8,
    m: i32,
    n: i32,
    alpha: T,
    a: &[T],
    lda: i32,
    x: &[T],
    incx: i32,
    beta: T,
    y: &mut [T],
    incy: i32,
) {
    let t = parse_trans(trans).unwrap_or_else(|| xerbla(name, 1));
    let m = to_usize(name, 2, m);
    let n = to_usize(name, 3, n);
    let lda = to_usize(name, 6, lda);
    if lda < m.max(1) || a.len() < needed_len(m, n, lda) {
        xerbla(name, 6);
    }
    if incx == 0 {
        xerbla(name, 8);
    }
    if incy == 0 {
        xerbla(name, 11);
    }
    let (lenx, leny) = if t == Trans::No { (n, m) } else { (m, n) };
    if x.len() < vector_span(lenx, incx) {
        xerbla(name, 7);
    }
    if y.len() < vector_span(leny, incy) {
        xerbla(name, 10);
    }
    if leny == 0 {
        return;
    }
    let a_at = |i: usize, j: usize| match t {
        Trans::No => a[j * lda + i],
        Trans::Yes => a[i * lda + j],
    };
    for i in 0..leny {
        let yi = &mut y[vector_index(i, leny, incy)];
        let mut acc = T::zero();
        if alpha != T::zero() {
            for j in 0..lenx {
                acc += a_at(i, j) * x[vector_index(j, lenx, incx)];
            }
        }
        *yi = if beta == T::zero() {
            alpha * acc
        } else {
            alpha * acc + beta * *yi
        };
    }
}

/// Element (i, j) of a symmetric matrix of which only the `uplo` triangle is stored.
fn sym_at<T: Copy>(a: &[T], lda: usize, uplo: Uplo, i: usize, j: usize) -> T {
    let (r, c) = match uplo {
        Uplo::Upper if i > j => (j, i),
        Uplo::Lower if i < j => (j, i),
        _ => (i, j),
    };
    a[c * lda + r]
}

/// y := α A x + β y, with A symmetric n × n given by its `uplo` triangle.
fn symv<T: RealField + Copy>(
    name: &str,
    uplo: u8,
    n: i32,
    alpha: T,
    a: &[T],
    lda: i32,
    x: &[T],
    incx: i32,
    beta: T,
    y: &mut [T],
    incy: i32,
) {
    let ul = parse_uplo(uplo).unwrap_or_else(|| xerbla(name, 1));
    let n = to_usize(name, 2, n);
    let lda = to_usize(name, 5, lda);
    if lda < n.max(1) || a.len() < needed_len(n, n, lda) {
        xerbla(name, 5);
    }
    if incx == 0 {
        xerbla(name, 7);
    }
    if incy == 0 {
        xerbla(name, 10);
    }
    if x.len() < vector_span(n, incx) {
        xerbla(name, 6);
    }
    if y.len() < vector_span(n, incy) {
        xerbla(name, 9);
    }
    for i in 0..n {
        let mut acc = T::zero();
        if alpha != T::zero() {
            for j in 0..n {
                acc += sym_at(a, lda, ul, i, j) * x[vector_index(j, n, incx)];
            }
        }
        let yi = &mut y[vector_index(i, n, incy)];
        *yi = if beta == T::zero() {
            alpha * acc
        } else {
            alpha * acc + beta * *yi
        };
    }
}

/// Writes `alpha * prod + beta * C` into the `uplo` triangle of C (n × n, leading dim `ldc`),
/// leaving the other triangle untouched, as `?syrk`/`?syr2k` do.
fn update_triangle<T: RealField + Copy>(
    c: &mut [T],
    ldc: usize,
    n: usize,
    ul: Uplo,
    alpha: T,
    prod: &[T],
    beta: T,
) {
    for j in 0..n {
        let rows = match ul {
            Uplo::Upper => 0..=j,
            Uplo::Lower => j..=n - 1,
        };
        for i in rows {
            let cij = &mut c[j * ldc + i];
            *cij = if beta == T::zero() {
                alpha * prod[j * n + i]
            } else {
                alpha * prod[j * n + i] + beta * *cij
            };
        }
    }
}

/// The `gemm` transposes giving op(X) op(Y)ᵀ for rank-k updates: A Bᵀ (N) or Aᵀ B (T).
fn outer_transposes(t: Trans) -> (Trans, Trans) {
    match t {
        Trans::No => (Trans::No, Trans::Yes),
        Trans::Yes => (Trans::Yes, Trans::No),
    }
}

/// Shared argument checks of `?syrk` and `?syr2k`; returns (uplo, trans, n, k, rows, cols of A).
fn check_rank_k(
    name: &str,
    uplo: u8,
    trans: u8,
    n: i32,
    k: i32,
) -> (Uplo, Trans, usize, usize, usize, usize) {
    let ul = parse_uplo(uplo).unwrap_or_else(|| xerbla(name, 1));
    let t = parse_trans(trans).unwrap_or_else(|| xerbla(name, 2));
    let n = to_usize(name, 3, n);
    let k = to_usize(name, 4, k);
    let (rows, cols) = if t == Trans::No { (n, k) } else { (k, n) };
    (ul, t, n, k, rows, cols)
}

/// C := α A Aᵀ + β C (trans = N, A n × k) or C := α Aᵀ A + β C (trans = T, A k × n).
fn syrk<T: RealField + Copy>(
    name: &str,
    uplo: u8,
    trans: u8,
    n: i32,
    k: i32,
    alpha: T,
    a: &[T],
    lda: i32,
    beta: T,
    c: &mut [T],
    ldc: i32,
) {
    let (ul, t, n, k, rows, cols) = check_rank_k(name, uplo, trans, n, k);
    let lda = to_usize(name, 7, lda);
    let ldc = to_usize(name, 10, ldc);
    if lda < rows.max(1) || a.len() < needed_len(rows, cols, lda) {
        xerbla(name, 7);
    }
    if ldc < n.max(1) || c.len() < needed_len(n, n, ldc) {
        xerbla(name, 10);
    }
    if n == 0 {
        return;
    }
    let mut prod = vec![T::zero(); n * n];
    if k > 0 && alpha != T::zero() {
        // op(A) is n × k: A itself for N, Aᵀ for T; the product is op(A) op(A)ᵀ.
        let (first, second) = outer_transposes(t);
        product_into(
            first,
            second,
            n,
            n,
            k,
            T::one(),
            a,
            lda,
            a,
            lda,
            T::zero(),
            &mut prod,
            n,
        );
    }
    update_triangle(c, ldc, n, ul, alpha, &prod, beta);
}

/// C := α (A Bᵀ + B Aᵀ) + β C (trans = N) or C := α (Aᵀ B + Bᵀ A) + β C (trans = T).
fn syr2k<T: RealField + Copy>(
    name: &str,
    uplo: u8,
    trans: u8,
    n: i32,
    k: i32,
    alpha: T,
    a: &[T],
    lda: i32,
    b: &[T],
    ldb: i32,
    beta: T,
    c: &mut [T],
    ldc: i32,
) {
    let (ul, t, n, k, rows, cols) = check_rank_k(name, uplo, trans, n, k);
    let lda = to_usize(name, 7, lda);
    let ldb = to_usize(name, 9, ldb);
    let ldc = to_usize(name, 12, ldc);
    if lda < rows.max(1) || a.len() < needed_len(rows, cols, lda) {
        xerbla(name, 7);
    }
    if ldb < rows.max(1) || b.len() < needed_len(rows, cols, ldb) {
        xerbla(name, 9);
    }
    if ldc < n.max(1) || c.len() < needed_len(n, n, ldc) {
        xerbla(name, 12);
    }
    if n == 0 {
        return;
    }
    let mut prod = vec![T::zero(); n * n];
    if k > 0 && alpha != T::zero() {
        let (first, second) = outer_transposes(t);
        product_into(
            first,
            second,
            n,
            n,
            k,
            T::one(),
            a,
            lda,
            b,
            ldb,
            T::zero(),
            &mut prod,
            n,
        );
        // op(A) op(B)ᵀ + its transpose.
        for j in 0..n {
            for i in 0..j {
                let sum = prod[j * n + i] + prod[i * n + j];
                prod[j * n + i] = sum;
                prod[i * n + j] = sum;
            }
            let d = prod[j * n + j];
            prod[j * n + j] = d + d;
        }
    }
    update_triangle(c, ldc, n, ul, alpha, &prod, beta);
}

macro_rules! precision {
    ($t:ty, $gemm:ident, $gemv:ident, $symv:ident, $syrk:ident, $syr2k:ident) => {
        /// General matrix product `C := α op(A) op(B) + β C` (reference BLAS semantics).
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `blas` crate's signature.
        pub unsafe fn $gemm(
            transa: u8,
            transb: u8,
            m: i32,
            n: i32,
            k: i32,
            alpha: $t,
            a: &[$t],
            lda: i32,
            b: &[$t],
            ldb: i32,
            beta: $t,
            c: &mut [$t],
            ldc: i32,
        ) {
            gemm(
                stringify!($gemm),
                transa,
                transb,
                m,
                n,
                k,
                alpha,
                a,
                lda,
                b,
                ldb,
                beta,
                c,
                ldc,
            )
        }

        /// Matrix-vector product `y := α op(A) x + β y` (reference BLAS semantics).
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `blas` crate's signature.
        pub unsafe fn $gemv(
            trans: u8,
            m: i32,
            n: i32,
            alpha: $t,
            a: &[$t],
            lda: i32,
            x: &[$t],
            incx: i32,
            beta: $t,
            y: &mut [$t],
            incy: i32,
        ) {
            gemv(
                stringify!($gemv),
                trans,
                m,
                n,
                alpha,
                a,
                lda,
                x,
                incx,
                beta,
                y,
                incy,
            )
        }

        /// Symmetric matrix-vector product `y := α A x + β y`, A given by its `uplo` triangle.
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `blas` crate's signature.
        pub unsafe fn $symv(
            uplo: u8,
            n: i32,
            alpha: $t,
            a: &[$t],
            lda: i32,
            x: &[$t],
            incx: i32,
            beta: $t,
            y: &mut [$t],
            incy: i32,
        ) {
            symv(
                stringify!($symv),
                uplo,
                n,
                alpha,
                a,
                lda,
                x,
                incx,
                beta,
                y,
                incy,
            )
        }

        /// Symmetric rank-k update of the `uplo` triangle of C.
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `blas` crate's signature.
        pub unsafe fn $syrk(
            uplo: u8,
            trans: u8,
            n: i32,
            k: i32,
            alpha: $t,
            a: &[$t],
            lda: i32,
            beta: $t,
            c: &mut [$t],
            ldc: i32,
        ) {
            syrk(
                stringify!($syrk),
                uplo,
                trans,
                n,
                k,
                alpha,
                a,
                lda,
                beta,
                c,
                ldc,
            )
        }

        /// Symmetric rank-2k update of the `uplo` triangle of C.
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `blas` crate's signature.
        pub unsafe fn $syr2k(
            uplo: u8,
            trans: u8,
            n: i32,
            k: i32,
            alpha: $t,
            a: &[$t],
            lda: i32,
            b: &[$t],
            ldb: i32,
            beta: $t,
            c: &mut [$t],
            ldc: i32,
        ) {
            syr2k(
                stringify!($syr2k),
                uplo,
                trans,
                n,
                k,
                alpha,
                a,
                lda,
                b,
                ldb,
                beta,
                c,
                ldc,
            )
        }
    };
}

precision!(f64, dgemm, dgemv, dsymv, dsyrk, dsyr2k);
precision!(f32, sgemm, sgemv, ssymv, ssyrk, ssyr2k);
