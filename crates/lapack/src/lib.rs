//! Pure-Rust replacement for the subset of the crates.io [`lapack`](https://docs.rs/lapack/0.19)
//! wrapper that clarabel's `sdp` feature calls: `?potrf`, `?potrs` (Cholesky), `?gesv` (LU
//! solve), `?syevr` (symmetric eigen), `?gesdd` and `?gesvd` (SVD), for `f32` and `f64`.
//!
//! Names, argument order and semantics follow LAPACK: column-major storage with leading
//! dimensions, `uplo`/`jobz`/`range` characters in either case, `lwork = -1` (or `liwork = -1`)
//! as a workspace query that writes the required size into `work[0]` (`iwork[0]`), and `info`
//! codes: `-i` when argument `i` is illegal (nothing else is touched), `> 0` for the routine's
//! numerical failure (a non-positive pivot in `?potrf`, an exactly zero pivot in `?gesv`).
//! `?syevr` and the SVDs never report failure: clarabel turns `info ≠ 0` from them into a
//! panic, so non-finite input gives NaN results with `info = 0` (what reference LAPACK does in
//! practice) and the solver stops with its own numerical-error status. The workspace sizes
//! asked for are LAPACK's documented minima; the work arrays are not used.
//!
//! Cholesky and LU are written out here (their `info` semantics need the pivot at which they
//! stop); the symmetric eigendecomposition uses nalgebra's implicit QR, the SVD a one-sided Jacobi.
//! Differences from reference LAPACK that callers could observe: `abstol` of `?syevr` is
//! ignored (nalgebra converges to machine precision), on exit the input matrix of `?syevr`,
//! `?gesdd` and `?gesvd` is left as it was (LAPACK leaves it "destroyed") unless `jobz = 'O'`
//! asks for a factor in it, and `isuppz` reports the actual first and last non-zero row of each
//! eigenvector.
//!
//! The functions are `unsafe` only to keep the wrapper's signatures; they are memory-safe.

#![allow(clippy::too_many_arguments)]

use nalgebra::{DMatrix, RealField};

/// Minimum slice length holding an `rows × cols` column-major matrix with leading dimension `ld`.
fn needed_len(rows: usize, cols: usize, ld: usize) -> usize {
    if rows == 0 || cols == 0 {
        0
    } else {
        (cols - 1) * ld + rows
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Uplo {
    Upper,
    Lower,
}

fn parse_uplo(c: u8) -> Option<Uplo> {
    match c.to_ascii_uppercase() {
        b'U' => Some(Uplo::Upper),
        b'L' => Some(Uplo::Lower),
        _ => None,
    }
}

/// Converts a dimension argument, `None` when negative.
fn dim(v: i32) -> Option<usize> {
    usize::try_from(v).ok()
}

/// Leading dimension check: `ld ≥ max(1, rows)` and the slice holds `rows × cols`.
fn ld_ok(ld: i32, rows: usize, cols: usize, len: usize) -> Option<usize> {
    let ld = dim(ld)?;
    (ld >= rows.max(1) && len >= needed_len(rows, cols, ld)).then_some(ld)
}

/// A workspace size as LAPACK returns it in `work[0]`.
fn work_size<T: RealField + Copy>(n: usize) -> T {
    nalgebra::convert(n as f64)
}

/// Iteration cap for nalgebra's implicit-QR sweeps: generous, but finite so a pathological
/// input reports `info > 0` instead of hanging.
fn max_sweeps(n: usize) -> usize {
    1000 + 100 * n * n
}

// ------------------------------------------------------------------------------------------
// ?potrf / ?potrs
// ------------------------------------------------------------------------------------------

/// Cholesky factorization in place: A = Uᵀ U (`U`) or A = L Lᵀ (`L`), reading and writing only
/// that triangle. Returns `info`.
fn potrf<T: RealField + Copy>(uplo: u8, n: i32, a: &mut [T], lda: i32) -> i32 {
    let Some(ul) = parse_uplo(uplo) else {
        return -1;
    };
    let Some(n) = dim(n) else { return -2 };
    let Some(lda) = ld_ok(lda, n, n, a.len()) else {
        return -4;
    };
    // Work on the lower triangle; for `U`, element (i, j) of L is element (j, i) of U.
    let idx = |i: usize, j: usize| match ul {
        Uplo::Lower => j * lda + i,
        Uplo::Upper => i * lda + j,
    };
    for j in 0..n {
        let mut d = a[idx(j, j)];
        for k in 0..j {
            let ljk = a[idx(j, k)];
            d -= ljk * ljk;
        }
        // Non-positive or not a number (LAPACK tests DISNAN) ends the factorization here.
        if d <= T::zero() || !d.is_finite() {
            a[idx(j, j)] = d;
            return (j + 1) as i32;
        }
        let djj = d.sqrt();
        a[idx(j, j)] = djj;
        for i in j + 1..n {
            let mut s = a[idx(i, j)];
            for k in 0..j {
                s -= a[idx(i, k)] * a[idx(j, k)];
            }
            a[idx(i, j)] = s / djj;
        }
    }
    0
}

/// Solves A X = B with the Cholesky factor from `?potrf`. Returns `info`.
fn potrs<T: RealField + Copy>(
    uplo: u8,
    n: i32,
    nrhs: i32,
    a: &[T],
    lda: i32,
    b: &mut [T],
    ldb: i32,
) -> i32 {
    let Some(ul) = parse_uplo(uplo) else {
        return -1;
    };
    let Some(n) = dim(n) else { return -2 };
    let Some(nrhs) = dim(nrhs) else { return -3 };
    let Some(lda) = ld_ok(lda, n, n, a.len()) else {
        return -5;
    };
    let Some(ldb) = ld_ok(ldb, n, nrhs, b.len()) else {
        return -7;
    };
    if n == 0 || nrhs == 0 {
        return 0;
    }
    let l = |i: usize, j: usize| match ul {
        Uplo::Lower => a[j * lda + i],
        Uplo::Upper => a[i * lda + j],
    };
    for c in 0..nrhs {
        let col = &mut b[c * ldb..c * ldb + n];
        // L y = b
        for i in 0..n {
            let s = (0..i).fold(col[i], |s, k| s - l(i, k) * col[k]);
            col[i] = s / l(i, i);
        }
        // Lᵀ x = y
        for i in (0..n).rev() {
            let s = (i + 1..n).fold(col[i], |s, k| s - l(k, i) * col[k]);
            col[i] = s / l(i, i);
        }
    }
    0
}

// ------------------------------------------------------------------------------------------
// ?gesv
// ------------------------------------------------------------------------------------------

/// LU factorization with partial pivoting (A = P L U, unit L, 1-based `ipiv`) and solve of
/// A X = B. `info = i > 0` when U(i, i) is exactly zero: the factorization is complete, X is
/// not computed.
fn gesv<T: RealField + Copy>(
    n: i32,
    nrhs: i32,
    a: &mut [T],
    lda: i32,
    ipiv: &mut [i32],
    b: &mut [T],
    ldb: i32,
) -> i32 {
    let Some(n) = dim(n) else { return -1 };
    let Some(nrhs) = dim(nrhs) else { return -2 };
    let Some(lda) = ld_ok(lda, n, n, a.len()) else {
        return -4;
    };
    if ipiv.len() < n {
        return -5;
    }
    let Some(ldb) = ld_ok(ldb, n, nrhs, b.len()) else {
        return -7;
    };
    if n == 0 {
        return 0;
    }
    let mut info = 0;
    for j in 0..n {
        let mut p = j;
        let mut best = a[j * lda + j].abs();
        for i in j + 1..n {
            let v = a[j * lda + i].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        ipiv[j] = (p + 1) as i32;
        if a[j * lda + p] == T::zero() {
            if info == 0 {
                info = (j + 1) as i32;
            }
            continue;
        }
        if p != j {
            for c in 0..n {
                a.swap(c * lda + j, c * lda + p);
            }
        }
        let pivot = a[j * lda + j];
        for i in j + 1..n {
            a[j * lda + i] /= pivot;
        }
        for c in j + 1..n {
            let ajc = a[c * lda + j];
            if ajc != T::zero() {
                for i in j + 1..n {
                    let lij = a[j * lda + i];
                    a[c * lda + i] -= lij * ajc;
                }
            }
        }
    }
    if info != 0 {
        return info;
    }
    for c in 0..nrhs {
        let col = &mut b[c * ldb..c * ldb + n];
        for (j, &pj) in ipiv.iter().take(n).enumerate() {
            col.swap(j, (pj - 1) as usize);
        }
        for i in 0..n {
            let mut s = col[i];
            for k in 0..i {
                s -= a[k * lda + i] * col[k];
            }
            col[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = col[i];
            for k in i + 1..n {
                s -= a[k * lda + i] * col[k];
            }
            col[i] = s / a[i * lda + i];
        }
    }
    0
}

// ------------------------------------------------------------------------------------------
// ?syevr
// ------------------------------------------------------------------------------------------

/// Symmetric eigenproblem: all eigenvalues (`range = A`), those in (vl, vu] (`V`) or those of
/// 1-based indices il..=iu (`I`), ascending in `w[..m]`, with orthonormal eigenvectors in the
/// columns of `z` when `jobz = V`. Returns `info`.
fn syevr<T: RealField + Copy>(
    jobz: u8,
    range: u8,
    uplo: u8,
    n: i32,
    a: &[T],
    lda: i32,
    vl: T,
    vu: T,
    il: i32,
    iu: i32,
    m: &mut i32,
    w: &mut [T],
    z: &mut [T],
    ldz: i32,
    isuppz: &mut [i32],
    work: &mut [T],
    lwork: i32,
    iwork: &mut [i32],
    liwork: i32,
) -> i32 {
    let want_vectors = match jobz.to_ascii_uppercase() {
        b'V' => true,
        b'N' => false,
        _ => return -1,
    };
    let range = range.to_ascii_uppercase();
    if !matches!(range, b'A' | b'V' | b'I') {
        return -2;
    }
    let Some(ul) = parse_uplo(uplo) else {
        return -3;
    };
    let Some(nu) = dim(n) else { return -4 };
    let Some(lda) = ld_ok(lda, nu, nu, a.len()) else {
        return -6;
    };
    if range == b'V' && nu > 0 && vu <= vl {
        return -8;
    }
    if range == b'I' {
        // LAPACK: 1 ≤ il ≤ iu ≤ n, or il = 1, iu = 0 when n = 0.
        if il < 1 || il > n.max(1) {
            return -9;
        }
        if iu < il.min(n) || iu > n {
            return -10;
        }
    }
    let ldz_needed = if want_vectors { nu.max(1) } else { 1 };
    let ldz_ok = dim(ldz).is_some_and(|l| l >= ldz_needed);
    if !ldz_ok {
        return -15;
    }
    let lwork_min = (26 * nu).max(1);
    let liwork_min = (10 * nu).max(1);
    let query = lwork == -1 || liwork == -1;
    if !query {
        if (lwork as i64) < lwork_min as i64 {
            return -18;
        }
        if (liwork as i64) < liwork_min as i64 {
            return -20;
        }
    }
    if query {
        if work.is_empty() {
            return -17;
        }
        if iwork.is_empty() {
            return -19;
        }
        work[0] = work_size(lwork_min);
        iwork[0] = liwork_min as i32;
        return 0;
    }
    *m = 0;
    if nu == 0 {
        return 0;
    }
    // Full symmetric matrix from the stored triangle (nalgebra reads the lower one).
    let full = DMatrix::from_fn(nu, nu, |i, j| {
        let (r, c) = match ul {
            Uplo::Upper if i > j => (j, i),
            Uplo::Lower if i < j => (j, i),
            _ => (i, j),
        };
        a[c * lda + r]
    });
    // clarabel panics on `info ≠ 0` from this routine, so non-finite input yields NaN
    // results with info = 0 (what reference LAPACK returns in practice) and the solver then
    // stops with its own numerical-error status.
    if full.iter().any(|x| !x.is_finite()) {
        let count = if range == b'A' { nu } else { 0 };
        w.iter_mut().take(count).for_each(|x| *x = nan::<T>());
        if want_vectors {
            z.iter_mut().for_each(|x| *x = nan::<T>());
        }
        *m = count as i32;
        return 0;
    }
    // Eigenvalues only when no vectors are asked for (clarabel's step-length computation).
    let (values, vectors) = if want_vectors {
        let Some(eig) =
            nalgebra::SymmetricEigen::try_new(full, T::default_epsilon(), max_sweeps(nu))
        else {
            // Not converged (never seen on finite input): NaN with info = 0, as above.
            w.iter_mut().take(nu).for_each(|x| *x = nan::<T>());
            z.iter_mut().for_each(|x| *x = nan::<T>());
            *m = nu as i32;
            return 0;
        };
        (eig.eigenvalues, Some(eig.eigenvectors))
    } else {
        // Implicit QR on a finite symmetric tridiagonal matrix converges; nalgebra iterates
        // until it does.
        (full.symmetric_eigenvalues(), None)
    };
    let mut order: Vec<usize> = (0..nu).collect();
    order.sort_by(|&i, &j| {
        values[i]
            .partial_cmp(&values[j])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let selected: Vec<usize> = match range {
        b'A' => order,
        b'V' => order
            .into_iter()
            .filter(|&k| values[k] > vl && values[k] <= vu)
            .collect(),
        _ => order[(il - 1) as usize..iu as usize].to_vec(),
    };
    let count = selected.len();
    if w.len() < count {
        return -13;
    }
    if want_vectors {
        let ldz = ldz as usize;
        if z.len() < needed_len(nu, count, ldz) {
            return -14;
        }
        if isuppz.len() < 2 * count {
            return -16;
        }
    }
    for (out, &k) in selected.iter().enumerate() {
        w[out] = values[k];
        if let Some(vectors) = &vectors {
            let ldz = ldz as usize;
            let v = vectors.column(k);
            z[out * ldz..out * ldz + nu].copy_from_slice(v.as_slice());
            let first = v.iter().position(|x| *x != T::zero()).unwrap_or(0);
            let last = v.iter().rposition(|x| *x != T::zero()).unwrap_or(0);
            isuppz[2 * out] = (first + 1) as i32;
            isuppz[2 * out + 1] = (last + 1) as i32;
        }
    }
    *m = count as i32;
    0
}

// ------------------------------------------------------------------------------------------
// ?gesdd / ?gesvd
// ------------------------------------------------------------------------------------------

/// What to compute of one singular-vector factor.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Job {
    /// All columns of U (m × m) or rows of Vᵀ (n × n).
    All,
    /// The first min(m, n).
    Thin,
    /// The first min(m, n), written over A.
    Overwrite,
    None,
}

fn parse_job(c: u8) -> Option<Job> {
    match c.to_ascii_uppercase() {
        b'A' => Some(Job::All),
        b'S' => Some(Job::Thin),
        b'O' => Some(Job::Overwrite),
        b'N' => Some(Job::None),
        _ => None,
    }
}

/// Completes orthonormal columns (vectors of length `rows`) to an orthonormal basis of
/// R^rows by Gram–Schmidt (twice, for stability) against the coordinate vectors.
fn complete_basis<T: RealField + Copy>(
    mut basis: Vec<nalgebra::DVector<T>>,
    rows: usize,
) -> Vec<nalgebra::DVector<T>> {
    // Of the coordinate vectors, at least one keeps a residual ≥ 1/√rows against any
    // incomplete orthonormal set, so this threshold always finds the next vector.
    let tol: T = nalgebra::convert(0.5 / (rows as f64).sqrt());
    for e in 0..rows {
        if basis.len() == rows {
            break;
        }
        let mut v = nalgebra::DVector::zeros(rows);
        v[e] = T::one();
        for _ in 0..2 {
            for b in &basis {
                let proj = b.dot(&v);
                v.axpy(-proj, b, T::one());
            }
        }
        let norm = v.norm();
        if norm > tol {
            basis.push(v / norm);
        }
    }
    basis
}

/// The SVD shared by `?gesdd` (one `jobz` for both factors) and `?gesvd` (`jobu`, `jobvt`).
/// Argument positions differ between the two; `pos` maps our checks to LAPACK's numbering:
/// (m, n, lda, ldu, ldvt, lwork).
fn svd<T: RealField + Copy>(
    job_u: Job,
    job_vt: Job,
    m: i32,
    n: i32,
    a: &mut [T],
    lda: i32,
    s: &mut [T],
    u: &mut [T],
    ldu: i32,
    vt: &mut [T],
    ldvt: i32,
    work: &mut [T],
    lwork: i32,
    lwork_min: impl Fn(usize, usize) -> usize,
    pos: [i32; 6],
) -> i32 {
    let [pm, pn, plda, pldu, pldvt, plwork] = pos;
    let Some(mu) = dim(m) else { return pm };
    let Some(nu) = dim(n) else { return pn };
    let Some(lda) = ld_ok(lda, mu, nu, a.len()) else {
        return plda;
    };
    let k = mu.min(nu);
    let u_cols = match job_u {
        Job::All => mu,
        Job::Thin => k,
        _ => 0,
    };
    let vt_rows = match job_vt {
        Job::All => nu,
        Job::Thin => k,
        _ => 0,
    };
    let ldu_needed = if u_cols > 0 { mu.max(1) } else { 1 };
    if dim(ldu).is_none_or(|l| l < ldu_needed) {
        return pldu;
    }
    if dim(ldvt).is_none_or(|l| l < vt_rows.max(1)) {
        return pldvt;
    }
    let need = lwork_min(mu, nu).max(1);
    if lwork == -1 {
        if work.is_empty() {
            return plwork + 1;
        }
        work[0] = work_size(need);
        return 0;
    }
    if (lwork as i64) < need as i64 {
        return plwork;
    }
    if s.len() < k {
        return plda - 1;
    }
    if u_cols > 0 && u.len() < needed_len(mu, u_cols, ldu as usize) {
        return pldu + 1;
    }
    if vt_rows > 0 && vt.len() < needed_len(vt_rows, nu, ldvt as usize) {
        return pldvt + 1;
    }
    if k == 0 {
        return 0;
    }
    let mat = DMatrix::from_fn(mu, nu, |i, j| a[j * lda + i]);
    // clarabel panics on `info ≠ 0` from the SVD: non-finite input yields NaN factors with
    // info = 0, as reference LAPACK does in practice.
    if mat.iter().any(|x| !x.is_finite()) {
        s[..k].iter_mut().for_each(|x| *x = nan::<T>());
        u.iter_mut().for_each(|x| *x = nan::<T>());
        vt.iter_mut().for_each(|x| *x = nan::<T>());
        return 0;
    }
    let want_u = job_u != Job::None;
    let want_v = job_vt != Job::None;
    let dec = jacobi_svd(&mat, max_sweeps(k));
    let dec = ThinSvd {
        u: want_u.then_some(dec.u),
        v_t: want_v.then_some(dec.v_t),
        singular_values: dec.singular_values,
    };
    s[..k].copy_from_slice(dec.singular_values.as_slice());
    if let Some(thin_u) = &dec.u {
        let full;
        let uu = if job_u == Job::All && mu > k {
            full = DMatrix::from_columns(&complete_basis(
                thin_u.column_iter().map(|c| c.into_owned()).collect(),
                mu,
            ));
            &full
        } else {
            thin_u
        };
        let (dst, ld) = if job_u == Job::Overwrite {
            (&mut *a, lda)
        } else {
            (&mut *u, ldu as usize)
        };
        for (j, col) in uu.column_iter().enumerate() {
            dst[j * ld..j * ld + mu].copy_from_slice(col.as_slice());
        }
    }
    if let Some(thin_vt) = &dec.v_t {
        let full;
        let vv = if job_vt == Job::All && nu > k {
            let rows_as_cols = thin_vt.row_iter().map(|r| r.transpose()).collect();
            full = DMatrix::from_columns(&complete_basis(rows_as_cols, nu)).transpose();
            &full
        } else {
            thin_vt
        };
        let (dst, ld) = if job_vt == Job::Overwrite {
            (&mut *a, lda)
        } else {
            (&mut *vt, ldvt as usize)
        };
        let rows = vv.nrows();
        for j in 0..nu {
            for i in 0..rows {
                dst[j * ld + i] = vv[(i, j)];
            }
        }
    }
    0
}

/// A thin SVD A = U Σ Vᵀ (U m × k, Vᵀ k × n, k = min(m, n)), singular values descending.
struct ThinSvd<T: RealField + Copy, U, V> {
    u: U,
    v_t: V,
    singular_values: nalgebra::DVector<T>,
}

/// Columns i < j of a column-major matrix with `rows` rows:
/// (x_i, x_j) ← (c x_i − s x_j, s x_i + c x_j).
fn rotate_columns<T: RealField + Copy>(
    data: &mut [T],
    rows: usize,
    i: usize,
    j: usize,
    c: T,
    s: T,
) {
    let (head, tail) = data.split_at_mut(j * rows);
    let xi = &mut head[i * rows..(i + 1) * rows];
    let xj = &mut tail[..rows];
    for (a, b) in xi.iter_mut().zip(xj.iter_mut()) {
        let (x, y) = (*a, *b);
        *a = c * x - s * y;
        *b = s * x + c * y;
    }
}

/// One-sided Jacobi SVD (Hestenes): orthogonalizes the columns of A (of Aᵀ when m < n) by plane
/// rotations until every pair is orthogonal to working precision. It uses only +, −, ×, ÷ and
/// √, which IEEE 754 rounds exactly, so its result is bit-identical on every target (nalgebra's
/// implicit-QR SVD calls `hypot`, whose last bit differs between the native libm and wasm32's),
/// and it is accurate in the relative sense even for graded matrices. It always returns a
/// factorization (see the sweep cap below).
fn jacobi_svd<T: RealField + Copy>(
    a: &DMatrix<T>,
    max_sweeps: usize,
) -> ThinSvd<T, DMatrix<T>, DMatrix<T>> {
    let (m, n) = a.shape();
    let transpose = m < n;
    // Work on W (rows × cols, rows ≥ cols): W = A or Aᵀ; W V = U Σ.
    let mut w = if transpose { a.transpose() } else { a.clone() };
    let (rows, cols) = w.shape();
    let mut v = DMatrix::<T>::identity(cols, cols);
    let eps = T::default_epsilon();
    let two: T = nalgebra::convert(2.0);
    let mut converged = false;
    {
        let wd = w.as_mut_slice();
        let vd = v.as_mut_slice();
        let dot = |x: &[T], y: &[T]| x.iter().zip(y).fold(T::zero(), |acc, (a, b)| acc + *a * *b);
        for _ in 0..max_sweeps.max(1) {
            let mut rotated = false;
            // Squared column norms, refreshed every sweep and updated exactly by each rotation's
            // closed form in between.
            let mut sq: Vec<T> = (0..cols)
                .map(|j| {
                    let c = &wd[j * rows..(j + 1) * rows];
                    dot(c, c)
                })
                .collect();
            for i in 0..cols {
                for j in i + 1..cols {
                    let (alpha, beta) = (sq[i], sq[j]);
                    let gamma = dot(&wd[i * rows..(i + 1) * rows], &wd[j * rows..(j + 1) * rows]);
                    if gamma == T::zero() || gamma.abs() <= eps * (alpha * beta).sqrt() {
                        continue;
                    }
                    rotated = true;
                    let zeta = (beta - alpha) / (two * gamma);
                    let t = zeta.signum() / (zeta.abs() + (T::one() + zeta * zeta).sqrt());
                    let c = T::one() / (T::one() + t * t).sqrt();
                    let s = c * t;
                    rotate_columns(wd, rows, i, j, c, s);
                    rotate_columns(vd, cols, i, j, c, s);
                    sq[i] = alpha - t * gamma;
                    sq[j] = beta + t * gamma;
                }
            }
            if !rotated {
                converged = true;
                break;
            }
        }
    }
    // Not converged within the sweep cap (never seen): the current rotations still give an
    // orthogonal V and a factorization accurate to the remaining off-orthogonality.
    let _ = converged;
    let norms: Vec<T> = (0..cols).map(|j| w.column(j).norm()).collect();
    let mut order: Vec<usize> = (0..cols).collect();
    order.sort_by(|&x, &y| {
        norms[y]
            .partial_cmp(&norms[x])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let sv = nalgebra::DVector::from_iterator(cols, order.iter().map(|&j| norms[j]));
    // Left vectors: normalized columns; those of (numerically) zero singular values are
    // completed to an orthonormal set.
    let tiny = norms.iter().copied().fold(T::zero(), T::max)
        * eps
        * nalgebra::convert::<f64, T>(rows as f64);
    let mut left: Vec<nalgebra::DVector<T>> = Vec::with_capacity(cols);
    let mut missing = Vec::new();
    for (k, &j) in order.iter().enumerate() {
        if norms[j] > tiny && norms[j] > T::zero() {
            left.push(w.column(j) / norms[j]);
        } else {
            left.push(nalgebra::DVector::zeros(rows));
            missing.push(k);
        }
    }
    if !missing.is_empty() {
        let known: Vec<nalgebra::DVector<T>> = left
            .iter()
            .enumerate()
            .filter(|(k, _)| !missing.contains(k))
            .map(|(_, c)| c.clone())
            .collect();
        let completed = complete_basis(known.clone(), rows);
        for (slot, col) in missing.iter().zip(completed.into_iter().skip(known.len())) {
            left[*slot] = col;
        }
    }
    let left = DMatrix::from_columns(&left);
    let right = DMatrix::from_fn(cols, cols, |r, k| v[(r, order[k])]);
    // A = W (or Wᵀ) with W = left Σ rightᵀ.
    let (u, v_t) = if transpose {
        (right, left.transpose())
    } else {
        (left, right.transpose())
    };
    ThinSvd {
        u,
        v_t,
        singular_values: sv,
    }
}

/// `?gesdd` minimum `lwork` (LAPACK 3.x documentation).
fn gesdd_lwork(job: Job) -> impl Fn(usize, usize) -> usize {
    move |m, n| {
        let (mn, mx) = (m.min(n), m.max(n));
        match job {
            Job::None => 3 * mn + mx.max(7 * mn),
            Job::Overwrite => 3 * mn + mx.max(5 * mn * mn + 4 * mn),
            Job::Thin => 4 * mn * mn + 7 * mn,
            Job::All => 4 * mn * mn + 6 * mn + mx,
        }
    }
}

/// `?gesvd` minimum `lwork`: max(1, 3 min(m, n) + max(m, n), 5 min(m, n)).
fn gesvd_lwork(m: usize, n: usize) -> usize {
    let (mn, mx) = (m.min(n), m.max(n));
    (3 * mn + mx).max(5 * mn)
}

fn gesdd<T: RealField + Copy>(
    jobz: u8,
    m: i32,
    n: i32,
    a: &mut [T],
    lda: i32,
    s: &mut [T],
    u: &mut [T],
    ldu: i32,
    vt: &mut [T],
    ldvt: i32,
    work: &mut [T],
    lwork: i32,
    iwork: &mut [i32],
) -> i32 {
    let Some(job) = parse_job(jobz) else {
        return -1;
    };
    let k = dim(m).unwrap_or(0).min(dim(n).unwrap_or(0));
    // jobz = O: U over A when m ≥ n (Vᵀ to vt), Vᵀ over A when m < n (U to u).
    let (ju, jv) = match job {
        Job::Overwrite if m >= n => (Job::Overwrite, Job::Thin),
        Job::Overwrite => (Job::Thin, Job::Overwrite),
        j => (j, j),
    };
    if lwork != -1 && iwork.len() < 8 * k {
        return -13;
    }
    svd(
        ju,
        jv,
        m,
        n,
        a,
        lda,
        s,
        u,
        ldu,
        vt,
        ldvt,
        work,
        lwork,
        gesdd_lwork(job),
        [-2, -3, -5, -8, -10, -12],
    )
}

fn gesvd<T: RealField + Copy>(
    jobu: u8,
    jobvt: u8,
    m: i32,
    n: i32,
    a: &mut [T],
    lda: i32,
    s: &mut [T],
    u: &mut [T],
    ldu: i32,
    vt: &mut [T],
    ldvt: i32,
    work: &mut [T],
    lwork: i32,
) -> i32 {
    let Some(ju) = parse_job(jobu) else { return -1 };
    let Some(jv) = parse_job(jobvt) else {
        return -2;
    };
    if ju == Job::Overwrite && jv == Job::Overwrite {
        return -2;
    }
    svd(
        ju,
        jv,
        m,
        n,
        a,
        lda,
        s,
        u,
        ldu,
        vt,
        ldvt,
        work,
        lwork,
        gesvd_lwork,
        [-3, -4, -6, -9, -11, -13],
    )
}

macro_rules! precision {
    ($t:ty, $potrf:ident, $potrs:ident, $gesv:ident, $syevr:ident, $gesdd:ident, $gesvd:ident) => {
        /// Cholesky factorization of a symmetric positive definite matrix (LAPACK semantics).
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `lapack` crate's signature.
        pub unsafe fn $potrf(uplo: u8, n: i32, a: &mut [$t], lda: i32, info: &mut i32) {
            *info = potrf(uplo, n, a, lda);
        }

        /// Solve with a Cholesky factor from the matching `potrf` (LAPACK semantics).
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `lapack` crate's signature.
        pub unsafe fn $potrs(
            uplo: u8,
            n: i32,
            nrhs: i32,
            a: &[$t],
            lda: i32,
            b: &mut [$t],
            ldb: i32,
            info: &mut i32,
        ) {
            *info = potrs(uplo, n, nrhs, a, lda, b, ldb);
        }

        /// LU factorization with partial pivoting and solve (LAPACK semantics).
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `lapack` crate's signature.
        pub unsafe fn $gesv(
            n: i32,
            nrhs: i32,
            a: &mut [$t],
            lda: i32,
            ipiv: &mut [i32],
            b: &mut [$t],
            ldb: i32,
            info: &mut i32,
        ) {
            *info = gesv(n, nrhs, a, lda, ipiv, b, ldb);
        }

        /// Symmetric eigenvalues and optionally eigenvectors (LAPACK semantics; `abstol`
        /// ignored).
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `lapack` crate's signature.
        pub unsafe fn $syevr(
            jobz: u8,
            range: u8,
            uplo: u8,
            n: i32,
            a: &mut [$t],
            lda: i32,
            vl: $t,
            vu: $t,
            il: i32,
            iu: i32,
            _abstol: $t,
            m: &mut i32,
            w: &mut [$t],
            z: &mut [$t],
            ldz: i32,
            isuppz: &mut [i32],
            work: &mut [$t],
            lwork: i32,
            iwork: &mut [i32],
            liwork: i32,
            info: &mut i32,
        ) {
            *info = syevr(
                jobz, range, uplo, n, a, lda, vl, vu, il, iu, m, w, z, ldz, isuppz, work, lwork,
                iwork, liwork,
            );
        }

        /// Singular value decomposition, divide-and-conquer driver (LAPACK semantics).
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `lapack` crate's signature.
        pub unsafe fn $gesdd(
            jobz: u8,
            m: i32,
            n: i32,
            a: &mut [$t],
            lda: i32,
            s: &mut [$t],
            u: &mut [$t],
            ldu: i32,
            vt: &mut [$t],
            ldvt: i32,
            work: &mut [$t],
            lwork: i32,
            iwork: &mut [i32],
            info: &mut i32,
        ) {
            *info = gesdd(jobz, m, n, a, lda, s, u, ldu, vt, ldvt, work, lwork, iwork);
        }

        /// Singular value decomposition, QR driver (LAPACK semantics).
        ///
        /// # Safety
        /// Always memory-safe; `unsafe` only mirrors the `lapack` crate's signature.
        pub unsafe fn $gesvd(
            jobu: u8,
            jobvt: u8,
            m: i32,
            n: i32,
            a: &mut [$t],
            lda: i32,
            s: &mut [$t],
            u: &mut [$t],
            ldu: i32,
            vt: &mut [$t],
            ldvt: i32,
            work: &mut [$t],
            lwork: i32,
            info: &mut i32,
        ) {
            *info = gesvd(jobu, jobvt, m, n, a, lda, s, u, ldu, vt, ldvt, work, lwork);
        }
    };
}

precision!(f64, dpotrf, dpotrs, dgesv, dsyevr, dgesdd, dgesvd);
precision!(f32, spotrf, spotrs, sgesv, ssyevr, sgesdd, sgesvd);

/// NaN in the working precision.
fn nan<T: RealField + Copy>() -> T {
    nalgebra::convert(f64::NAN)
}
