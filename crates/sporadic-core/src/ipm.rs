//! A dense primal–dual interior-point method for the small SDPs of LMI (23), in the
//! inequality ("dual") form
//!
//! ```text
//! maximize bᵀy  subject to  Z_k = C_k − Σ_i y_i F_{k,i} ⪰ 0 for every block k,
//! ```
//!
//! whose dual is  minimize Σ_k ⟨C_k, X_k⟩  subject to  Σ_k ⟨F_{k,i}, X_k⟩ = b_i, X_k ⪰ 0.
//!
//! Infeasible start (X = ξI, Z = ηI), the HKM search direction and Mehrotra's
//! predictor–corrector, as in SDPT3 (Toh, Todd, Tütüncü). The Schur complement
//! M_ij = Σ_k ⟨F_{k,i}, X_k F_{k,j} Z_k⁻¹⟩ is formed densely as the Gram matrix of
//! G_{k,i} = L_k⁻¹ F_{k,i} R_k (X_k = R_k R_kᵀ, Z_k = L_k L_kᵀ), so it is symmetric positive
//! definite by construction. It is used for n + p ≤ `lmi::IPM_MAX_DIMENSION` (blocks of at
//! most 12 × 12, at most 90 variables): dense linear algebra in plain loops in a fixed order
//! (no FMA, no SIMD dispatch), so a solve gives the same bits on every target. Each step is
//! 0.98 of the longest that keeps X (or Z) in the cone, at most 1; the longest comes from the
//! least eigenvalue of R⁻¹ ΔX R⁻ᵀ (tridiagonal reduction and Sturm bisection).
//!
//! Measured on Example 1's LMI (23) (n + p = 9, 47 variables): 9 iterations at (λ, γ) =
//! (2, 0.1) in the design's coordinates, 7–11 posed in a certified point's, about 0.15 ms an
//! iteration against clarabel's 0.2 ms. At n + p = 20 (`two-output`) an iteration took 8.5 ms
//! against clarabel's 4.7 ms with faer: the dense Schur complement grows as (n + p)⁴.
//!
//! Whatever this method returns is a candidate: `lmi.rs` checks every point by eigenvalues.

/// What ended a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum IpmStatus {
    /// The caller's test accepted an iterate.
    Stopped,
    /// Residuals and gap below [`TOLERANCE`].
    Converged,
    /// Both objectives negative and within half the dual's magnitude of each other,
    /// residuals ≤ 10⁻⁶ ([`IpmProblem::stop_at_negative_optimum`]): bᵀy ≤ optimum ≤ ⟨C, X⟩
    /// up to the residuals, so the optimum is negative.
    NegativeOptimum,
    MaxIterations,
    /// A Cholesky factor failed (the iterates left the cone numerically).
    NumericalError,
}

/// Relative residuals and gap of a converged solve.
pub(crate) const TOLERANCE: f64 = 1e-8;
/// Iterations before [`IpmStatus::MaxIterations`].
pub(crate) const MAX_ITERATIONS: u32 = 60;

/// One block: dimension, C_k and the non-zero F_{k,i} (dense, column-major).
#[derive(Clone, Debug)]
pub(crate) struct IpmBlock {
    pub(crate) dim: usize,
    pub(crate) constant: Vec<f64>,
    pub(crate) columns: Vec<(usize, Vec<f64>)>,
}

/// The problem: b and the blocks.
#[derive(Clone, Debug)]
pub(crate) struct IpmProblem {
    pub(crate) objective: Vec<f64>,
    pub(crate) blocks: Vec<IpmBlock>,
    /// Stop with [`IpmStatus::NegativeOptimum`] once both objectives are negative (a
    /// feasibility problem posed as max t, where only the sign of the optimum matters).
    pub(crate) stop_at_negative_optimum: bool,
}

/// The last iterate and how the solve ended.
#[derive(Clone, Debug)]
pub(crate) struct IpmOutcome {
    pub(crate) y: Vec<f64>,
    pub(crate) status: IpmStatus,
    pub(crate) iterations: u32,
    /// bᵀy.
    pub(crate) dual_objective: f64,
    /// Σ ⟨C_k, X_k⟩.
    pub(crate) primal_objective: f64,
    /// ‖b − 𝒜(X)‖ / (1 + ‖b‖).
    pub(crate) primal_residual: f64,
    /// ‖C − Z − 𝒜*(y)‖ / (1 + ‖C‖).
    pub(crate) dual_residual: f64,
}

// ---- dense d × d helpers, column-major -------------------------------------------------

/// Lower Cholesky factor of a symmetric positive definite matrix (reads the lower triangle).
fn cholesky(a: &[f64], d: usize) -> Option<Vec<f64>> {
    // Row-major while factoring, so the inner sums run over contiguous rows.
    let mut rows = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let s = a[i + j * d] - dot(&rows[i * d..i * d + j], &rows[j * d..j * d + j]);
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return None;
                }
                rows[i * d + i] = s.sqrt();
            } else {
                rows[i * d + j] = s / rows[j * d + j];
            }
        }
    }
    let mut l = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            l[i + j * d] = rows[i * d + j];
        }
    }
    Some(l)
}

/// L⁻¹ of a lower triangular L.
fn lower_inverse(l: &[f64], d: usize) -> Vec<f64> {
    let mut inv = vec![0.0; d * d];
    for j in 0..d {
        inv[j + j * d] = 1.0 / l[j + j * d];
        for i in j + 1..d {
            let mut s = 0.0;
            for k in j..i {
                s += l[i + k * d] * inv[k + j * d];
            }
            inv[i + j * d] = -s / l[i + i * d];
        }
    }
    inv
}

/// Which factor of a product is lower triangular: its zeros are skipped, never added.
#[derive(Clone, Copy, PartialEq)]
enum Lower {
    Neither,
    Left,
    Right,
}

/// A B (d × d, column-major), column by column as axpys over the columns of A, skipping the
/// zero entries of B and, by `lower`, the structural zeros of a triangular factor.
fn product(a: &[f64], b: &[f64], d: usize, lower: Lower) -> Vec<f64> {
    let mut c = vec![0.0; d * d];
    for j in 0..d {
        let cj = &mut c[j * d..(j + 1) * d];
        let first_k = if lower == Lower::Right { j } else { 0 };
        for k in first_k..d {
            let bkj = b[k + j * d];
            if bkj != 0.0 {
                let first_row = if lower == Lower::Left { k } else { 0 };
                for (ci, ai) in cj[first_row..]
                    .iter_mut()
                    .zip(&a[k * d + first_row..(k + 1) * d])
                {
                    *ci += ai * bkj;
                }
            }
        }
    }
    c
}

/// A B.
fn mul(a: &[f64], b: &[f64], d: usize) -> Vec<f64> {
    product(a, b, d, Lower::Neither)
}

/// L B for a lower triangular L.
fn lower_mul(l: &[f64], b: &[f64], d: usize) -> Vec<f64> {
    product(l, b, d, Lower::Left)
}

/// F R for a lower triangular R.
fn mul_lower(f: &[f64], r: &[f64], d: usize) -> Vec<f64> {
    product(f, r, d, Lower::Right)
}

/// Aᵀ B.
fn mul_tn(a: &[f64], b: &[f64], d: usize) -> Vec<f64> {
    let mut c = vec![0.0; d * d];
    for j in 0..d {
        for i in 0..d {
            c[i + j * d] = dot(&a[i * d..(i + 1) * d], &b[j * d..(j + 1) * d]);
        }
    }
    c
}

/// Σ a_i b_i in four interleaved partial sums (a fixed order: the same bits on every target,
/// and independent chains the compiler can vectorize).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    for (x, y) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let tail = n - n % 4;
    for (x, y) in a[tail..].iter().zip(&b[tail..]) {
        acc[0] += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// L⁻¹ F R for a lower triangular L⁻¹ and R: densely, or as Σ F_ab L⁻¹e_a (Rᵀe_b)ᵀ when F has
/// fewer than d non-zeros (the unit matrices of P1 and P2).
fn congruence_factor(l_inv: &[f64], f: &[f64], r: &[f64], d: usize) -> Vec<f64> {
    let nnz = f.iter().filter(|v| **v != 0.0).count();
    if nnz >= d {
        return lower_mul(l_inv, &mul_lower(f, r, d), d);
    }
    let mut g = vec![0.0; d * d];
    for b in 0..d {
        for a in 0..d {
            let fab = f[a + b * d];
            if fab == 0.0 {
                continue;
            }
            // column c of (L⁻¹ e_a)(Rᵀ e_b)ᵀ is L⁻¹[:, a] · R[b, c]; R[b, c] = 0 for c > b.
            for c in 0..=b {
                let w = fab * r[b + c * d];
                for (gi, li) in g[c * d + a..(c + 1) * d]
                    .iter_mut()
                    .zip(&l_inv[a * d + a..(a + 1) * d])
                {
                    *gi += w * li;
                }
            }
        }
    }
    g
}

/// (A + Aᵀ)/2 in place.
fn symmetrize(a: &mut [f64], d: usize) {
    for j in 0..d {
        for i in j + 1..d {
            let m = 0.5 * (a[i + j * d] + a[j + i * d]);
            a[i + j * d] = m;
            a[j + i * d] = m;
        }
    }
}

fn identity(d: usize, scale: f64) -> Vec<f64> {
    let mut a = vec![0.0; d * d];
    for i in 0..d {
        a[i + i * d] = scale;
    }
    a
}

/// The largest α ≤ 1/(1 − …) with A + α Δ ⪰ 0, for A = R Rᵀ (R⁻¹ = `r_inv`): −1/λ_min of
/// R⁻¹ Δ R⁻ᵀ, or +∞ when that is ⪰ 0. None when the eigenvalues fail.
fn max_step(r_inv: &[f64], delta: &[f64], d: usize) -> Option<f64> {
    let left = lower_mul(r_inv, delta, d);
    // (R⁻¹ Δ) R⁻ᵀ = (R⁻¹ (R⁻¹ Δ)ᵀ)ᵀ, and Δ is symmetric.
    let mut s = vec![0.0; d * d];
    for j in 0..d {
        for i in 0..d {
            // (left R⁻ᵀ)_{ij} = Σ_k left_{ik} r_inv_{jk}
            let mut v = 0.0;
            for k in 0..=j {
                v += left[i + k * d] * r_inv[j + k * d];
            }
            s[i + j * d] = v;
        }
    }
    symmetrize(&mut s, d);
    let lo = least_eigenvalue(&mut s, d)?;
    Some(if lo < 0.0 { -1.0 / lo } else { f64::INFINITY })
}

/// The least eigenvalue of a symmetric matrix (overwritten): Householder reduction to
/// tridiagonal form, then bisection on Sturm counts to 10⁻¹⁰ of the Gershgorin width. A
/// fixed order of operations and about 2d³ flops, far less than a full eigendecomposition;
/// a step length needs no more accuracy. None for a non-finite matrix.
fn least_eigenvalue(a: &mut [f64], d: usize) -> Option<f64> {
    if a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut v = vec![0.0; d];
    let mut p = vec![0.0; d];
    for k in 0..d.saturating_sub(2) {
        let norm = a[k + 1 + k * d..(k + 1) * d]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        if norm == 0.0 {
            continue;
        }
        let x0 = a[k + 1 + k * d];
        let alpha = if x0 > 0.0 { -norm } else { norm };
        for i in k + 1..d {
            v[i] = a[i + k * d];
        }
        v[k + 1] -= alpha;
        let vn = v[k + 1..].iter().map(|x| x * x).sum::<f64>().sqrt();
        if vn == 0.0 {
            continue;
        }
        v[k + 1..].iter_mut().for_each(|x| *x /= vn);
        // A₂₂ ← H A₂₂ H, H = I − 2vvᵀ: p = A₂₂ v, q = p − (vᵀp) v, A₂₂ −= 2(vqᵀ + qvᵀ).
        for i in k + 1..d {
            p[i] = (k + 1..d).map(|j| a[i + j * d] * v[j]).sum();
        }
        let vp: f64 = (k + 1..d).map(|i| v[i] * p[i]).sum();
        for i in k + 1..d {
            p[i] -= vp * v[i];
        }
        for j in k + 1..d {
            for i in k + 1..d {
                a[i + j * d] -= 2.0 * (v[i] * p[j] + p[i] * v[j]);
            }
        }
        a[k + 1 + k * d] = alpha;
        a[k + (k + 1) * d] = alpha;
    }
    let diag = |i: usize| a[i + i * d];
    let off = |i: usize| a[i + 1 + i * d];
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..d {
        let r =
            if i > 0 { off(i - 1).abs() } else { 0.0 } + if i + 1 < d { off(i).abs() } else { 0.0 };
        lo = lo.min(diag(i) - r);
        hi = hi.max(diag(i) + r);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    // Eigenvalues below x: the negative pivots of T − x I.
    let below = |x: f64| {
        let mut count = 0;
        let mut q = 1.0;
        for i in 0..d {
            let b2 = if i > 0 { off(i - 1) * off(i - 1) } else { 0.0 };
            q = diag(i) - x - if i > 0 { b2 / q } else { 0.0 };
            if q == 0.0 {
                q = -f64::EPSILON * (hi - lo).abs().max(f64::MIN_POSITIVE);
            }
            if q < 0.0 {
                count += 1;
            }
        }
        count
    };
    let tol = 1e-10 * (hi - lo).abs().max(f64::MIN_POSITIVE);
    let (mut lower, mut upper) = (lo, hi);
    while upper - lower > tol {
        let mid = 0.5 * (lower + upper);
        if mid <= lower || mid >= upper {
            break;
        }
        if below(mid) >= 1 {
            upper = mid;
        } else {
            lower = mid;
        }
    }
    Some(lower)
}

/// Solves M z = r by the Cholesky factor of M (m × m, column-major), in place.
fn cholesky_solve(l: &[f64], m: usize, r: &mut [f64]) {
    for i in 0..m {
        let mut s = r[i];
        for k in 0..i {
            s -= l[i + k * m] * r[k];
        }
        r[i] = s / l[i + i * m];
    }
    for i in (0..m).rev() {
        let mut s = r[i];
        for k in i + 1..m {
            s -= l[k + i * m] * r[k];
        }
        r[i] = s / l[i + i * m];
    }
}

// ---- the method ------------------------------------------------------------------------

/// A step: the directions and the primal and dual step lengths.
struct Step {
    dx: Vec<Vec<f64>>,
    dy: Vec<f64>,
    dz: Vec<Vec<f64>>,
    ap: f64,
    ad: f64,
}

/// The per-block factors of one iterate.
struct Factors {
    /// R for X = R Rᵀ.
    x_factor: Vec<f64>,
    /// R⁻¹.
    x_inv_factor: Vec<f64>,
    /// L⁻¹ for Z = L Lᵀ.
    z_inv_factor: Vec<f64>,
    /// Z⁻¹.
    z_inv: Vec<f64>,
}

impl IpmProblem {
    fn n_vars(&self) -> usize {
        self.objective.len()
    }

    /// 𝒜(Y)_i = Σ_k ⟨F_{k,i}, Y_k⟩, added to `out`.
    fn apply(&self, y: &[Vec<f64>], out: &mut [f64]) {
        for (block, yk) in self.blocks.iter().zip(y) {
            for (i, f) in &block.columns {
                out[*i] += dot(f, yk);
            }
        }
    }

    /// 𝒜*(v)_k = Σ_i v_i F_{k,i}.
    fn adjoint(&self, v: &[f64]) -> Vec<Vec<f64>> {
        self.blocks
            .iter()
            .map(|block| {
                let mut s = vec![0.0; block.dim * block.dim];
                for (i, f) in &block.columns {
                    let vi = v[*i];
                    if vi != 0.0 {
                        for (a, b) in s.iter_mut().zip(f) {
                            *a += vi * b;
                        }
                    }
                }
                s
            })
            .collect()
    }

    /// Solves from the infeasible start; after every iteration `accept(y)` may end it
    /// (a feasibility search's test of the iterate).
    pub(crate) fn solve(
        &self,
        mut accept: impl FnMut(&[f64]) -> crate::error::Result<bool>,
    ) -> crate::error::Result<IpmOutcome> {
        let m = self.n_vars();
        let n_total: usize = self.blocks.iter().map(|b| b.dim).sum();
        let b = &self.objective;
        let b_norm = dot(b, b).sqrt();
        let c_norm = self
            .blocks
            .iter()
            .map(|k| dot(&k.constant, &k.constant))
            .sum::<f64>()
            .sqrt();
        // SDPT3's starting point: X = ξ I, Z = η I.
        let mut f_norms = vec![0.0f64; m];
        for block in &self.blocks {
            for (i, f) in &block.columns {
                f_norms[*i] += dot(f, f);
            }
        }
        let sqrt_n = (n_total as f64).sqrt();
        let mut xi = 10.0f64.max(sqrt_n);
        let mut eta = 10.0f64.max(sqrt_n).max(c_norm);
        for (bi, fi) in b.iter().zip(&f_norms) {
            let fi = fi.sqrt();
            xi = xi.max(n_total as f64 * (1.0 + bi.abs()) / (1.0 + fi));
            eta = eta.max(fi);
        }
        let mut x: Vec<Vec<f64>> = self.blocks.iter().map(|k| identity(k.dim, xi)).collect();
        let mut z: Vec<Vec<f64>> = self.blocks.iter().map(|k| identity(k.dim, eta)).collect();
        let mut y = vec![0.0; m];
        let outcome = |y: &[f64], status, iterations, x: &[Vec<f64>], z: &[Vec<f64>]| {
            let (rp, rd) = self.residuals(x, z, y);
            IpmOutcome {
                y: y.to_vec(),
                status,
                iterations,
                dual_objective: dot(b, y),
                primal_objective: self.primal_objective(x),
                primal_residual: dot(&rp, &rp).sqrt() / (1.0 + b_norm),
                dual_residual: rd.iter().map(|r| dot(r, r)).sum::<f64>().sqrt() / (1.0 + c_norm),
            }
        };
        for iteration in 1..=MAX_ITERATIONS {
            let Some(Step { dx, dy, dz, ap, ad }) = self.step(&x, &z, &y, n_total) else {
                return Ok(outcome(
                    &y,
                    IpmStatus::NumericalError,
                    iteration - 1,
                    &x,
                    &z,
                ));
            };
            for (xk, d) in x.iter_mut().zip(&dx) {
                xk.iter_mut().zip(d).for_each(|(a, b)| *a += ap * b);
            }
            for (zk, d) in z.iter_mut().zip(&dz) {
                zk.iter_mut().zip(d).for_each(|(a, b)| *a += ad * b);
            }
            y.iter_mut().zip(&dy).for_each(|(a, b)| *a += ad * b);
            if accept(&y)? {
                return Ok(outcome(&y, IpmStatus::Stopped, iteration, &x, &z));
            }
            let done = outcome(&y, IpmStatus::Converged, iteration, &x, &z);
            let gap = (done.primal_objective - done.dual_objective).abs()
                / (1.0 + done.primal_objective.abs() + done.dual_objective.abs());
            if gap.max(done.primal_residual).max(done.dual_residual) <= TOLERANCE {
                return Ok(done);
            }
            // The primal objective bounds the optimum from above (up to the residuals).
            if self.stop_at_negative_optimum
                && done.primal_residual <= 1e-6
                && done.dual_residual <= 1e-6
                && done.primal_objective < 0.0
                && done.dual_objective < 0.0
                && done.primal_objective - done.dual_objective <= 0.5 * done.dual_objective.abs()
            {
                return Ok(IpmOutcome {
                    status: IpmStatus::NegativeOptimum,
                    ..done
                });
            }
        }
        Ok(outcome(
            &y,
            IpmStatus::MaxIterations,
            MAX_ITERATIONS,
            &x,
            &z,
        ))
    }

    /// One predictor–corrector step from (X, y, Z): the predictor (σ = 0), Mehrotra's
    /// σ = (μ_aff/μ)³, the corrector with the second-order term, and 0.98 of the longest
    /// steps in the cone (at most 1). None when a factor or a direction fails.
    fn step(&self, x: &[Vec<f64>], z: &[Vec<f64>], y: &[f64], n_total: usize) -> Option<Step> {
        let factors = self.factor(x, z)?;
        let schur = self.schur_factor(&factors)?;
        let (_, rd) = self.residuals(x, z, y);
        let mu = x.iter().zip(z).map(|(a, b)| dot(a, b)).sum::<f64>() / n_total as f64;
        let pred = self.direction(x, &rd, &factors, &schur, 0.0, None)?;
        let (ap, ad) = self.step_lengths(&factors, &pred.0, &pred.2)?;
        let (ap, ad) = (ap.min(1.0), ad.min(1.0));
        let mu_aff = x
            .iter()
            .zip(z)
            .zip(pred.0.iter().zip(&pred.2))
            .map(|((xk, zk), (dx, dz))| {
                xk.iter()
                    .zip(dx)
                    .zip(zk.iter().zip(dz))
                    .map(|((xv, dxv), (zv, dzv))| (xv + ap * dxv) * (zv + ad * dzv))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / n_total as f64;
        // Cubed by multiplication: `powi` is not correctly rounded, and its last bit differs
        // between native and wasm32 (ARCHITECTURE.md, "Determinism across targets").
        let ratio = (mu_aff / mu).clamp(0.0, 1.0);
        let sigma = ratio * ratio * ratio;
        let (dx, dy, dz) = self.direction(
            x,
            &rd,
            &factors,
            &schur,
            sigma * mu,
            Some((&pred.0, &pred.2)),
        )?;
        let (ap, ad) = self.step_lengths(&factors, &dx, &dz)?;
        Some(Step {
            dx,
            dy,
            dz,
            ap: (0.98 * ap).min(1.0),
            ad: (0.98 * ad).min(1.0),
        })
    }

    fn primal_objective(&self, x: &[Vec<f64>]) -> f64 {
        self.blocks
            .iter()
            .zip(x)
            .map(|(k, xk)| dot(&k.constant, xk))
            .sum()
    }

    /// R_p = b − 𝒜(X), R_d = C − Z − 𝒜*(y).
    fn residuals(&self, x: &[Vec<f64>], z: &[Vec<f64>], y: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let mut ax = vec![0.0; self.n_vars()];
        self.apply(x, &mut ax);
        let rp = self.objective.iter().zip(&ax).map(|(b, a)| b - a).collect();
        let mut rd = self.adjoint(y);
        for ((r, k), zk) in rd.iter_mut().zip(&self.blocks).zip(z) {
            for ((rv, cv), zv) in r.iter_mut().zip(&k.constant).zip(zk) {
                *rv = cv - zv - *rv;
            }
        }
        (rp, rd)
    }

    fn factor(&self, x: &[Vec<f64>], z: &[Vec<f64>]) -> Option<Vec<Factors>> {
        self.blocks
            .iter()
            .zip(x.iter().zip(z))
            .map(|(k, (xk, zk))| {
                let d = k.dim;
                let x_factor = cholesky(xk, d)?;
                let x_inv_factor = lower_inverse(&x_factor, d);
                let z_inv_factor = lower_inverse(&cholesky(zk, d)?, d);
                let z_inv = mul_tn(&z_inv_factor, &z_inv_factor, d);
                Some(Factors {
                    x_factor,
                    x_inv_factor,
                    z_inv_factor,
                    z_inv,
                })
            })
            .collect()
    }

    /// The Cholesky factor of M_ij = Σ_k ⟨G_{k,i}, G_{k,j}⟩, G = L⁻¹ F R (X = R Rᵀ).
    fn schur_factor(&self, factors: &[Factors]) -> Option<Vec<f64>> {
        let m = self.n_vars();
        let mut schur = vec![0.0; m * m];
        for (block, fk) in self.blocks.iter().zip(factors) {
            let d = block.dim;
            let r = &fk.x_factor;
            let g: Vec<Vec<f64>> = block
                .columns
                .iter()
                .map(|(_, f)| congruence_factor(&fk.z_inv_factor, f, r, d))
                .collect();
            for (a, (i, _)) in block.columns.iter().enumerate() {
                for (bidx, (j, _)) in block.columns.iter().enumerate().skip(a) {
                    let v = dot(&g[a], &g[bidx]);
                    let (lo, hi) = if i <= j { (*i, *j) } else { (*j, *i) };
                    schur[hi + lo * m] += v;
                }
            }
        }
        // Lower triangle filled. Near the optimum M is nearly singular: the smallest shift
        // of its diagonal that factors keeps the direction defined.
        let diag_max = (0..m).map(|i| schur[i + i * m]).fold(0.0f64, f64::max);
        for shift in [1e-14, 1e-12, 1e-10, 1e-8] {
            let mut a = schur.clone();
            for i in 0..m {
                a[i + i * m] += shift * diag_max;
            }
            if let Some(l) = cholesky(&a, m) {
                return Some(l);
            }
        }
        None
    }

    /// The HKM direction for target σμ (`target`), with Mehrotra's second-order term when
    /// the predictor (ΔX_a, ΔZ_a) is given: (ΔX, Δy, ΔZ).
    #[allow(clippy::type_complexity)]
    fn direction(
        &self,
        x: &[Vec<f64>],
        rd: &[Vec<f64>],
        factors: &[Factors],
        schur: &[f64],
        target: f64,
        predictor: Option<(&[Vec<f64>], &[Vec<f64>])>,
    ) -> Option<(Vec<Vec<f64>>, Vec<f64>, Vec<Vec<f64>>)> {
        let m = self.n_vars();
        // (X R_d + ΔX_a ΔZ_a) Z⁻¹ per block.
        let mut w: Vec<Vec<f64>> = Vec::with_capacity(self.blocks.len());
        for (k, block) in self.blocks.iter().enumerate() {
            let d = block.dim;
            let mut t = mul(&x[k], &rd[k], d);
            if let Some((dxa, dza)) = predictor {
                let c = mul(&dxa[k], &dza[k], d);
                t.iter_mut().zip(&c).for_each(|(a, b)| *a += b);
            }
            w.push(mul(&t, &factors[k].z_inv, d));
        }
        let mut rhs = self.objective.clone();
        self.apply(&w, &mut rhs);
        if target != 0.0 {
            let mut az = vec![0.0; m];
            let zinv: Vec<Vec<f64>> = factors.iter().map(|f| f.z_inv.clone()).collect();
            self.apply(&zinv, &mut az);
            rhs.iter_mut().zip(&az).for_each(|(r, a)| *r -= target * a);
        }
        cholesky_solve(schur, m, &mut rhs);
        if rhs.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let dy = rhs;
        let a_dy = self.adjoint(&dy);
        let mut dz = Vec::with_capacity(self.blocks.len());
        let mut dx = Vec::with_capacity(self.blocks.len());
        for (k, block) in self.blocks.iter().enumerate() {
            let d = block.dim;
            let dzk: Vec<f64> = rd[k].iter().zip(&a_dy[k]).map(|(r, a)| r - a).collect();
            // ΔX = σμ Z⁻¹ − X − (X ΔZ + ΔX_a ΔZ_a) Z⁻¹
            let mut t = mul(&x[k], &dzk, d);
            if let Some((dxa, dza)) = predictor {
                let c = mul(&dxa[k], &dza[k], d);
                t.iter_mut().zip(&c).for_each(|(a, b)| *a += b);
            }
            let t = mul(&t, &factors[k].z_inv, d);
            let mut dxk: Vec<f64> = (0..d * d)
                .map(|e| target * factors[k].z_inv[e] - x[k][e] - t[e])
                .collect();
            symmetrize(&mut dxk, d);
            let mut dzk = dzk;
            symmetrize(&mut dzk, d);
            dx.push(dxk);
            dz.push(dzk);
        }
        Some((dx, dy, dz))
    }

    /// The largest steps keeping X and Z in the cone (∞ when a direction never leaves it).
    fn step_lengths(
        &self,
        factors: &[Factors],
        dx: &[Vec<f64>],
        dz: &[Vec<f64>],
    ) -> Option<(f64, f64)> {
        let mut ap = f64::INFINITY;
        let mut ad = f64::INFINITY;
        for ((block, f), (dxk, dzk)) in self.blocks.iter().zip(factors).zip(dx.iter().zip(dz)) {
            ap = ap.min(max_step(&f.x_inv_factor, dxk, block.dim)?);
            ad = ad.min(max_step(&f.z_inv_factor, dzk, block.dim)?);
        }
        Some((ap, ad))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// max t s.t. [[1 − t, y], [y, 1 − t]]... a 2 × 2 example with a known optimum:
    /// maximize y subject to [[1, y], [y, 1]] ⪰ 0 has optimum y = 1.
    #[test]
    fn least_eigenvalue_agrees_with_nalgebra() {
        let m = nalgebra::DMatrix::from_fn(6, 6, |i, j| {
            let (i, j) = (i.min(j) as f64, i.max(j) as f64);
            (1.0 + i * 0.7 - j * 0.3).sin() * 3.0 + if i == j { i - 2.0 } else { 0.0 }
        });
        let want = crate::linalg::symmetric_eigenvalues(&m).expect("eig")[0];
        let mut flat = m.as_slice().to_vec();
        let got = least_eigenvalue(&mut flat, 6).expect("finite");
        assert!(
            (got - want).abs() < 1e-8 * want.abs().max(1.0),
            "{got} vs {want}"
        );
    }

    /// maximize t subject to A − t I ⪰ 0 has the optimum λ_min(A).
    #[test]
    fn largest_shift_of_a_symmetric_matrix_is_its_least_eigenvalue() {
        for (seed, d) in [(1u64, 3usize), (2, 5), (3, 8)] {
            let a = nalgebra::DMatrix::from_fn(d, d, |i, j| {
                let (i, j) = (i.min(j) as f64, i.max(j) as f64);
                ((seed as f64) * 1.3 + i * 0.7 + j * 1.9).sin() + if i == j { 0.5 } else { 0.0 }
            });
            let mut eye = vec![0.0; d * d];
            for i in 0..d {
                eye[i + i * d] = 1.0;
            }
            let problem = IpmProblem {
                objective: vec![1.0],
                blocks: vec![IpmBlock {
                    dim: d,
                    constant: a.as_slice().to_vec(),
                    columns: vec![(0, eye)],
                }],
                stop_at_negative_optimum: false,
            };
            let out = problem.solve(|_| Ok(false)).expect("solve");
            let want = crate::linalg::symmetric_eigenvalues(&a).expect("eig")[0];
            assert_eq!(out.status, IpmStatus::Converged, "{out:?}");
            assert!(
                (out.y[0] - want).abs() < 1e-7 * want.abs().max(1.0),
                "{} vs {want}",
                out.y[0]
            );
        }
    }

    /// maximize t subject to −1 − t ≥ 0: the optimum −1 is negative, and the solve says so
    /// before converging when asked to.
    #[test]
    fn a_negative_optimum_ends_the_solve_when_asked() {
        let problem = |stop| IpmProblem {
            objective: vec![1.0],
            blocks: vec![IpmBlock {
                dim: 1,
                constant: vec![-1.0],
                columns: vec![(0, vec![1.0])],
            }],
            stop_at_negative_optimum: stop,
        };
        let stopped = problem(true).solve(|_| Ok(false)).expect("solve");
        assert_eq!(stopped.status, IpmStatus::NegativeOptimum, "{stopped:?}");
        let converged = problem(false).solve(|_| Ok(false)).expect("solve");
        assert_eq!(converged.status, IpmStatus::Converged, "{converged:?}");
        assert!((converged.y[0] + 1.0).abs() < 1e-7, "{converged:?}");
        assert!(stopped.iterations <= converged.iterations);
    }

    #[test]
    fn two_by_two_optimum_is_one() {
        let problem = IpmProblem {
            objective: vec![1.0],
            blocks: vec![IpmBlock {
                dim: 2,
                constant: vec![1.0, 0.0, 0.0, 1.0],
                columns: vec![(0, vec![0.0, -1.0, -1.0, 0.0])],
            }],
            stop_at_negative_optimum: false,
        };
        let out = problem.solve(|_| Ok(false)).expect("solve");
        assert_eq!(out.status, IpmStatus::Converged, "{out:?}");
        assert!((out.y[0] - 1.0).abs() < 1e-6, "{out:?}");
    }
}
