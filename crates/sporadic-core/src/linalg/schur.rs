//! Eigenvalues of a general real matrix through its real Schur form, robust on the matrices
//! control theory is made of: nilpotent chains of integrators, defective Jordan blocks,
//! derogatory and companion matrices, entries spanning 1e±8.
//!
//! The algorithm follows LAPACK's: balancing by permutations and powers of two (`dgebal`),
//! Householder reduction to Hessenberg form (`dgehd2`), and the implicit double-shift QR
//! iteration of `dlahqr` with its conservative deflation criterion (Ahues and Tisseur),
//! exceptional shifts every 10 iterations without deflation, and the standardized 2 × 2
//! blocks of `dlanv2`. Only + − × ÷ and √ are used, so native and wasm32 results agree to
//! the bit. A backward-stable method gives eigenvalues accurate to about ε^{1/k}·‖A‖ for a
//! Jordan block of size k; the callers' tolerances account for that.

use nalgebra::DMatrix;

/// Iterations allowed per eigenvalue, as LAPACK's `dlahqr` (30 × max(10, n) in all).
const ITERATIONS_PER_EIGENVALUE: usize = 30;
/// An exceptional shift every this many iterations without a deflation.
const EXCEPTIONAL_SHIFT_PERIOD: usize = 10;

/// The real Schur form of the balanced matrix, D⁻¹Pᵀ A P D = Z T Zᵀ, and A's eigenvalues
/// ([`RealSchur::eigenvalues_of`] computes the eigenvalues alone).
#[derive(Clone, Debug)]
pub struct RealSchur {
    /// Quasi-upper-triangular T: 1 × 1 blocks for real eigenvalues, standardized 2 × 2 blocks
    /// (equal diagonal, off-diagonals of opposite sign) for complex pairs.
    pub t: DMatrix<f64>,
    /// Orthogonal Z with A = Z T Zᵀ.
    pub z: DMatrix<f64>,
    /// Eigenvalues (re, im) in the order of T's diagonal; conjugate pairs adjacent, im > 0 first.
    pub eigenvalues: Vec<(f64, f64)>,
}

/// Why the iteration stopped without a Schur form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoConvergence {
    /// Eigenvalues not found (the active block's size).
    pub remaining: usize,
}

fn ulp() -> f64 {
    f64::EPSILON // dlamch('P') = eps × base
}

fn safe_min() -> f64 {
    f64::MIN_POSITIVE
}

/// √(x² + y²) without overflow, with + − × ÷ √ only (LAPACK's `dlapy2`).
fn hypot(x: f64, y: f64) -> f64 {
    let (xa, ya) = (x.abs(), y.abs());
    let w = xa.max(ya);
    let z = xa.min(ya);
    if z == 0.0 || w > f64::MAX {
        w
    } else {
        let q = z / w;
        w * (1.0 + q * q).sqrt()
    }
}

fn sign(a: f64, b: f64) -> f64 {
    if b.is_sign_negative() {
        -a.abs()
    } else {
        a.abs()
    }
}

/// Balances A in place (`dgebal`, job 'B'): a permutation isolating eigenvalues, then a
/// diagonal scaling by powers of two that makes rows and columns of similar norm. Returns
/// (ilo, ihi), the 0-based active block, inclusive.
fn balance(a: &mut DMatrix<f64>) -> (usize, usize) {
    let n = a.nrows();
    let swap = |a: &mut DMatrix<f64>, i: usize, j: usize, rows_to: usize, cols_from: usize| {
        if i == j {
            return;
        }
        for r in 0..rows_to {
            a.swap((r, i), (r, j));
        }
        for c in cols_from..n {
            a.swap((i, c), (j, c));
        }
    };
    // Rows with zero off-diagonal entries in the active columns isolate an eigenvalue: push
    // them to the bottom.
    let mut k = 0;
    let mut l = n;
    while let Some(i) = (0..l)
        .rev()
        .find(|&i| (0..l).all(|j| j == i || a[(i, j)] == 0.0))
    {
        swap(a, i, l - 1, l, k);
        if l == 1 {
            return (0, 0);
        }
        l -= 1;
    }
    // Columns likewise: push them to the left.
    while let Some(j) = (k..l).find(|&j| (k..l).all(|i| i == j || a[(i, j)] == 0.0)) {
        swap(a, j, k, l, k);
        k += 1;
    }
    // Scaling by powers of two until no row/column pair improves by 5 %.
    const RADIX: f64 = 2.0;
    let sfmin1 = safe_min() / ulp();
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * RADIX;
    let sfmax2 = 1.0 / sfmin2;
    let mut scale = vec![1.0; n];
    let mut changed = true;
    let mut sweeps = 0;
    while changed && sweeps < 1000 {
        changed = false;
        sweeps += 1;
        for i in k..l {
            let mut c = (k..l).map(|r| a[(r, i)] * a[(r, i)]).sum::<f64>().sqrt();
            let mut r = (k..l).map(|cc| a[(i, cc)] * a[(i, cc)]).sum::<f64>().sqrt();
            let mut ca = (0..l).map(|rr| a[(rr, i)].abs()).fold(0.0, f64::max);
            let mut ra = (k..n).map(|cc| a[(i, cc)].abs()).fold(0.0, f64::max);
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut g = r / RADIX;
            let mut f: f64 = 1.0;
            let s = c + r;
            while c < g && f.max(c).max(ca) < sfmax2 && r.min(g).min(ra) > sfmin2 {
                f *= RADIX;
                c *= RADIX;
                ca *= RADIX;
                r /= RADIX;
                g /= RADIX;
                ra /= RADIX;
            }
            g = c / RADIX;
            while g >= r && r.max(ra) < sfmax2 && f.min(c).min(g).min(ca) > sfmin2 {
                f /= RADIX;
                c /= RADIX;
                g /= RADIX;
                ca /= RADIX;
                r *= RADIX;
                ra *= RADIX;
            }
            if c + r >= 0.95 * s {
                continue;
            }
            if f < 1.0 && scale[i] < 1.0 && f * scale[i] <= sfmin1 {
                continue;
            }
            if f > 1.0 && scale[i] > 1.0 && scale[i] >= sfmax1 / f {
                continue;
            }
            scale[i] *= f;
            changed = true;
            for cc in k..n {
                a[(i, cc)] /= f;
            }
            for rr in 0..l {
                a[(rr, i)] *= f;
            }
        }
    }
    (k, l - 1)
}

/// A Householder reflector H = I − τ v vᵀ, v = (1, x), with H (α, x) = (β, 0) (`dlarfg`).
/// Overwrites `x` with the tail of v and returns (β, τ).
fn householder(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let xnorm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let beta = -sign(hypot(alpha, xnorm), alpha);
    let tau = (beta - alpha) / beta;
    let s = 1.0 / (alpha - beta);
    for v in x.iter_mut() {
        *v *= s;
    }
    (beta, tau)
}

/// Reduces A to upper Hessenberg form H = Qᵀ A Q on the active block (`dgehd2`); applies Q
/// to `z` from the right.
/// Without `vectors`, z is left as it is (eigenvalues only).
fn hessenberg(a: &mut DMatrix<f64>, z: &mut DMatrix<f64>, ilo: usize, ihi: usize, vectors: bool) {
    let n = a.nrows();
    let mut v = vec![0.0; n];
    for k in ilo..ihi.saturating_sub(1) {
        // Reflector for a[k+1..=ihi, k].
        let m = ihi - k;
        let alpha = a[(k + 1, k)];
        for (t, r) in (k + 2..=ihi).enumerate() {
            v[t] = a[(r, k)];
        }
        let (beta, tau) = householder(alpha, &mut v[..m - 1]);
        a[(k + 1, k)] = beta;
        for r in k + 2..=ihi {
            a[(r, k)] = 0.0;
        }
        if tau == 0.0 {
            continue;
        }
        let vec_at = |i: usize| if i == 0 { 1.0 } else { v[i - 1] };
        // From the left on rows k+1..=ihi, columns k+1..n.
        for c in k + 1..n {
            let mut s = 0.0;
            for i in 0..m {
                s += vec_at(i) * a[(k + 1 + i, c)];
            }
            s *= tau;
            for i in 0..m {
                a[(k + 1 + i, c)] -= s * vec_at(i);
            }
        }
        // From the right on rows 0..=ihi (and on every row of z), columns k+1..=ihi.
        let right = |mat: &mut DMatrix<f64>, rows: usize| {
            for r in 0..rows {
                let mut s = 0.0;
                for i in 0..m {
                    s += mat[(r, k + 1 + i)] * vec_at(i);
                }
                s *= tau;
                for i in 0..m {
                    mat[(r, k + 1 + i)] -= s * vec_at(i);
                }
            }
        };
        right(a, ihi + 1);
        if vectors {
            right(z, n);
        }
    }
}

/// Rotation applied to rows i, j of `m` over columns `cols`: (x, y) ← (c x + s y, c y − s x).
fn rotate_rows(
    m: &mut DMatrix<f64>,
    i: usize,
    j: usize,
    cols: std::ops::Range<usize>,
    c: f64,
    s: f64,
) {
    for col in cols {
        let (x, y) = (m[(i, col)], m[(j, col)]);
        m[(i, col)] = c * x + s * y;
        m[(j, col)] = c * y - s * x;
    }
}

/// The same on columns i, j over rows `rows`.
fn rotate_cols(
    m: &mut DMatrix<f64>,
    i: usize,
    j: usize,
    rows: std::ops::Range<usize>,
    c: f64,
    s: f64,
) {
    for row in rows {
        let (x, y) = (m[(row, i)], m[(row, j)]);
        m[(row, i)] = c * x + s * y;
        m[(row, j)] = c * y - s * x;
    }
}

/// The standardized Schur factorization of a real 2 × 2 block (`dlanv2`): returns the new
/// (a, b, c, d), the eigenvalues, and the rotation (cs, sn).
#[allow(clippy::type_complexity)]
fn standardize_2x2(
    mut a: f64,
    mut b: f64,
    mut c: f64,
    mut d: f64,
) -> ([f64; 4], [(f64, f64); 2], (f64, f64)) {
    const MULTPL: f64 = 4.0;
    let eps = ulp();
    let safmn2 = 2f64.powi(((safe_min() / eps).ln() / 2f64.ln() / 2.0) as i32);
    let safmx2 = 1.0 / safmn2;
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        // Swap rows and columns.
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && sign(1.0, b) != sign(1.0, c) {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * sign(1.0, b) * sign(1.0, c);
        let scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= MULTPL * eps {
            // Real eigenvalues.
            z = p + sign(scale.sqrt() * z.sqrt(), p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            let tau = hypot(c, z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex, or nearly equal real eigenvalues: make the diagonal equal.
            let mut sigma = b + c;
            let mut temp = temp;
            for _ in 0..=20 {
                let scale = temp.abs().max(sigma.abs());
                if scale >= safmx2 {
                    sigma *= safmn2;
                    temp *= safmn2;
                } else if scale <= safmn2 {
                    sigma *= safmx2;
                    temp *= safmx2;
                } else {
                    break;
                }
            }
            p = 0.5 * temp;
            let mut tau = hypot(sigma, temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * sign(1.0, sigma);
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if sign(1.0, b) == sign(1.0, c) {
                        // Real eigenvalues: reduce to upper triangular form.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = sign(sab * sac, c);
                        tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    let (rt1i, rt2i) = if c == 0.0 {
        (0.0, 0.0)
    } else {
        let i = b.abs().sqrt() * c.abs().sqrt();
        (i, -i)
    };
    ([a, b, c, d], [(a, rt1i), (d, rt2i)], (cs, sn))
}

/// The double-shift QR iteration on the Hessenberg block ilo..=ihi. With `vectors` (`dlahqr`
/// with WANTT and WANTZ) T overwrites `h` and the transformations accumulate in `z`; without
/// (neither), only the eigenvalues are meaningful: `h` outside the active blocks and `z` are
/// left part-way.
fn hessenberg_qr(
    h: &mut DMatrix<f64>,
    z: &mut DMatrix<f64>,
    ilo: usize,
    ihi: usize,
    wr: &mut [f64],
    wi: &mut [f64],
    vectors: bool,
) -> Result<(), NoConvergence> {
    let n = h.nrows();
    for j in ilo..ihi.saturating_sub(1) {
        h[(j + 2, j)] = 0.0;
        if j + 3 <= ihi {
            h[(j + 3, j)] = 0.0;
        }
    }
    let nh = ihi - ilo + 1;
    let ulp = ulp();
    let smlnum = safe_min() * (nh as f64 / ulp);
    let itmax = ITERATIONS_PER_EIGENVALUE * nh.max(10);
    let hnorm = h.norm();
    let mut kdefl = 0usize;
    // The rows and columns a sweep updates: all of them for the Schur form T (and Z), the
    // active block only for eigenvalues (`dlahqr` without WANTT): the block's own entries,
    // and so the eigenvalues, are the same to the bit either way.
    let (mut i1, mut i2) = (0usize, n - 1);
    let mut i = ihi as isize;
    while i >= ilo as isize {
        let iu = i as usize;
        let mut l = ilo;
        let mut converged = false;
        for _ in 0..=itmax {
            // A single small subdiagonal entry.
            let mut k = iu;
            while k > l {
                // Negligible against the matrix: dropping it is a perturbation of ulp·‖H‖,
                // within backward stability. (dlahqr's relative test below alone never
                // deflates a block of zero eigenvalues whose entries are all tiny, as a
                // low-rank matrix of order 400 has.)
                if h[(k, k - 1)].abs() <= smlnum.max(ulp * hnorm) {
                    break;
                }
                let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
                if tst == 0.0 {
                    if k >= ilo + 2 {
                        tst += h[(k - 1, k - 2)].abs();
                    }
                    if k < ihi {
                        tst += h[(k + 1, k)].abs();
                    }
                }
                if h[(k, k - 1)].abs() <= ulp * tst {
                    let ab = h[(k, k - 1)].abs().max(h[(k - 1, k)].abs());
                    let ba = h[(k, k - 1)].abs().min(h[(k - 1, k)].abs());
                    let aa = h[(k, k)].abs().max((h[(k - 1, k - 1)] - h[(k, k)]).abs());
                    let bb = h[(k, k)].abs().min((h[(k - 1, k - 1)] - h[(k, k)]).abs());
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > ilo {
                h[(l, l - 1)] = 0.0;
            }
            if l + 1 >= iu {
                converged = true;
                break;
            }
            if !vectors {
                (i1, i2) = (l, iu);
            }
            kdefl += 1;
            // Shifts: exceptional every 10 iterations without deflation, else Francis'.
            let (h11, h12, h21, h22);
            if kdefl.is_multiple_of(2 * EXCEPTIONAL_SHIFT_PERIOD) {
                let s = h[(iu, iu - 1)].abs() + h[(iu - 1, iu - 2)].abs();
                h11 = 0.75 * s + h[(iu, iu)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else if kdefl.is_multiple_of(EXCEPTIONAL_SHIFT_PERIOD) {
                let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
                h11 = 0.75 * s + h[(l, l)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[(iu - 1, iu - 1)];
                h21 = h[(iu, iu - 1)];
                h12 = h[(iu - 1, iu)];
                h22 = h[(iu, iu)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                (rt1r, rt1i, rt2r, rt2i) = (0.0, 0.0, 0.0, 0.0);
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = (h11 + h22) / 2.0;
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    // Real shifts: use the one closer to h22, twice.
                    let a = tr + rtdisc;
                    let b = tr - rtdisc;
                    let r = if (a - h22).abs() <= (b - h22).abs() {
                        a * s
                    } else {
                        b * s
                    };
                    rt1r = r;
                    rt2r = r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }
            // Two consecutive small subdiagonal entries.
            let mut m = iu - 2;
            let mut v = [0.0; 3];
            loop {
                let h21s0 = h[(m + 1, m)];
                let s = (h[(m, m)] - rt2r).abs() + rt2i.abs() + h21s0.abs();
                let h21s = h21s0 / s;
                v[0] = h21s * h[(m, m + 1)] + (h[(m, m)] - rt1r) * ((h[(m, m)] - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h01 = v[0].abs()
                    * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
                if h00 <= ulp * h01 {
                    break;
                }
                m -= 1;
            }
            // The double-shift QR sweep.
            for k in m..iu {
                let nr = 3.min(iu - k + 1);
                if k > m {
                    for (t, vt) in v.iter_mut().enumerate().take(nr) {
                        *vt = h[(k + t, k - 1)];
                    }
                }
                let (beta, t1) = householder(v[0], &mut v[1..nr]);
                v[0] = beta;
                if k > m {
                    h[(k, k - 1)] = v[0];
                    h[(k + 1, k - 1)] = 0.0;
                    if k < iu - 1 {
                        h[(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    // Not H(k, k−1) = −H(k, k−1): that misbehaves when v(2), v(3) underflow.
                    h[(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    for j in k..=i2 {
                        let sum = h[(k, j)] + v2 * h[(k + 1, j)] + v3 * h[(k + 2, j)];
                        h[(k, j)] -= sum * t1;
                        h[(k + 1, j)] -= sum * t2;
                        h[(k + 2, j)] -= sum * t3;
                    }
                    for j in i1..=(k + 3).min(iu) {
                        let sum = h[(j, k)] + v2 * h[(j, k + 1)] + v3 * h[(j, k + 2)];
                        h[(j, k)] -= sum * t1;
                        h[(j, k + 1)] -= sum * t2;
                        h[(j, k + 2)] -= sum * t3;
                    }
                    for j in (0..n).filter(|_| vectors) {
                        let sum = z[(j, k)] + v2 * z[(j, k + 1)] + v3 * z[(j, k + 2)];
                        z[(j, k)] -= sum * t1;
                        z[(j, k + 1)] -= sum * t2;
                        z[(j, k + 2)] -= sum * t3;
                    }
                } else if nr == 2 {
                    for j in k..=i2 {
                        let sum = h[(k, j)] + v2 * h[(k + 1, j)];
                        h[(k, j)] -= sum * t1;
                        h[(k + 1, j)] -= sum * t2;
                    }
                    for j in i1..=iu {
                        let sum = h[(j, k)] + v2 * h[(j, k + 1)];
                        h[(j, k)] -= sum * t1;
                        h[(j, k + 1)] -= sum * t2;
                    }
                    for j in (0..n).filter(|_| vectors) {
                        let sum = z[(j, k)] + v2 * z[(j, k + 1)];
                        z[(j, k)] -= sum * t1;
                        z[(j, k + 1)] -= sum * t2;
                    }
                }
            }
        }
        if !converged {
            return Err(NoConvergence {
                remaining: iu + 1 - ilo,
            });
        }
        if l == iu {
            wr[iu] = h[(iu, iu)];
            wi[iu] = 0.0;
        } else {
            // l == iu − 1: a 2 × 2 block.
            let (block, eig, (cs, sn)) = standardize_2x2(
                h[(iu - 1, iu - 1)],
                h[(iu - 1, iu)],
                h[(iu, iu - 1)],
                h[(iu, iu)],
            );
            h[(iu - 1, iu - 1)] = block[0];
            h[(iu - 1, iu)] = block[1];
            h[(iu, iu - 1)] = block[2];
            h[(iu, iu)] = block[3];
            (wr[iu - 1], wi[iu - 1]) = eig[0];
            (wr[iu], wi[iu]) = eig[1];
            if vectors {
                if i2 > iu {
                    rotate_rows(h, iu - 1, iu, iu + 1..i2 + 1, cs, sn);
                }
                rotate_cols(h, iu - 1, iu, i1..iu - 1, cs, sn);
                rotate_cols(z, iu - 1, iu, 0..n, cs, sn);
            }
        }
        kdefl = 0;
        i = l as isize - 1;
    }
    Ok(())
}

impl RealSchur {
    /// The real Schur form of `a` (which must be square with finite entries). Balancing is a
    /// similarity too, so T is the Schur form of the balanced matrix D⁻¹Pᵀ A P D and Z its
    /// Schur vectors; `eigenvalues` are A's.
    pub fn new(a: &DMatrix<f64>) -> Result<Self, NoConvergence> {
        Self::compute(a, true)
    }

    /// A's eigenvalues alone, those of [`RealSchur::new`] bit for bit: the sweeps update the
    /// active block only and no Schur vectors (Example 1's 45 × 45 second-moment generator,
    /// the exact rate of every certified design).
    pub fn eigenvalues_of(a: &DMatrix<f64>) -> Result<Vec<(f64, f64)>, NoConvergence> {
        Self::compute(a, false).map(|s| s.eigenvalues)
    }

    /// The Schur form, or with `vectors` false the eigenvalues only (T and Z then hold
    /// intermediate values).
    fn compute(a: &DMatrix<f64>, vectors: bool) -> Result<Self, NoConvergence> {
        let n = a.nrows();
        let mut t = a.clone();
        let mut z = DMatrix::identity(n, n);
        if n == 0 {
            return Ok(Self {
                t,
                z,
                eigenvalues: Vec::new(),
            });
        }
        // Scale by a power of two into a safe range first (as `dgeev`): the balancing norms
        // and the QR sweep square entries, which overflows from about 1e154 on.
        let anrm = t.amax();
        let scale = if anrm > 0.0 && !(1e-100..=1e100).contains(&anrm) {
            2f64.powi(-(anrm.log2().round() as i32))
        } else {
            1.0
        };
        if scale != 1.0 {
            t *= scale;
        }
        let (ilo, ihi) = balance(&mut t);
        hessenberg(&mut t, &mut z, ilo, ihi, vectors);
        let mut wr = vec![0.0; n];
        let mut wi = vec![0.0; n];
        for i in (0..ilo).chain(ihi + 1..n) {
            wr[i] = t[(i, i)];
        }
        if ihi > ilo {
            hessenberg_qr(&mut t, &mut z, ilo, ihi, &mut wr, &mut wi, vectors)?;
        } else {
            wr[ilo] = t[(ilo, ilo)];
        }
        if scale != 1.0 {
            t /= scale;
            for (r, i) in wr.iter_mut().zip(wi.iter_mut()) {
                *r /= scale;
                *i /= scale;
            }
        }
        Ok(Self {
            t,
            z,
            eigenvalues: wr.into_iter().zip(wi).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schur(a: &DMatrix<f64>) -> RealSchur {
        RealSchur::new(a).expect("converges")
    }

    /// Z T Zᵀ reproduces the balanced matrix: checked through its invariants instead.
    fn check_invariants(a: &DMatrix<f64>, eig: &[(f64, f64)]) {
        let n = a.nrows();
        let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
        let sum: f64 = eig.iter().map(|e| e.0).sum();
        let scale = 1.0 + a.amax() * n as f64;
        assert!(
            (trace - sum).abs() <= 1e-10 * scale,
            "trace {trace} vs {sum}"
        );
        let imag: f64 = eig.iter().map(|e| e.1).sum();
        assert!(imag.abs() <= 1e-10 * scale, "conjugate pairs");
    }

    #[test]
    fn schur_vectors_are_orthogonal_and_t_is_quasi_triangular() {
        let a = DMatrix::from_fn(7, 7, |i, j| {
            ((i * 5 + j * 3) % 7) as f64 - 3.0 + if i == j { 0.5 } else { 0.0 }
        });
        let s = schur(&a);
        let eye = DMatrix::<f64>::identity(7, 7);
        assert!((s.z.transpose() * &s.z - eye).amax() < 1e-13);
        for j in 0..7 {
            for i in j + 2..7 {
                assert_eq!(s.t[(i, j)], 0.0, "({i}, {j}) below the subdiagonal");
            }
        }
        check_invariants(&a, &s.eigenvalues);
    }

    /// Eigenvalues alone are those of the full Schur form, bit for bit: dense, graded,
    /// defective, companion, block-triangular (early deflations) and rotation matrices.
    #[test]
    fn eigenvalues_alone_equal_the_schur_forms_bit_for_bit() {
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let mut unit = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut matrices = Vec::new();
        for n in [1, 2, 3, 5, 9, 17, 45] {
            matrices.push(DMatrix::from_fn(n, n, |_, _| unit()));
            matrices.push(DMatrix::from_fn(n, n, |i, j| {
                unit() * 10f64.powi(i as i32 - j as i32)
            }));
            // A Jordan chain, and a companion matrix.
            matrices.push(DMatrix::from_fn(n, n, |i, j| {
                if j == i + 1 {
                    1.0
                } else if i == j {
                    -0.5
                } else {
                    0.0
                }
            }));
            matrices.push(DMatrix::from_fn(n, n, |i, j| {
                if i == 0 {
                    -1.0 / (j + 1) as f64
                } else if i == j + 1 {
                    1.0
                } else {
                    0.0
                }
            }));
            // Block upper-triangular: rotations on the diagonal, coupling above.
            matrices.push(DMatrix::from_fn(n, n, |i, j| {
                match (i / 2 == j / 2, i < j) {
                    (true, _) if i != j => {
                        if i < j {
                            1.0 + i as f64
                        } else {
                            -1.0
                        }
                    }
                    (true, _) => 0.1 * i as f64,
                    (false, true) => unit(),
                    _ => 0.0,
                }
            }));
        }
        for (k, a) in matrices.iter().enumerate() {
            let full = schur(a).eigenvalues;
            let alone = RealSchur::eigenvalues_of(a).expect("converges");
            let bits = |e: &[(f64, f64)]| {
                e.iter()
                    .map(|(r, i)| (r.to_bits(), i.to_bits()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&alone), bits(&full), "matrix {k} ({0}×{0})", a.nrows());
        }
    }

    #[test]
    fn a_two_by_two_rotation_has_the_pair_plus_minus_i() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let e = schur(&a).eigenvalues;
        assert_eq!(e.len(), 2);
        assert!((e[0].0).abs() < 1e-15 && (e[0].1.abs() - 1.0).abs() < 1e-15);
    }
}
