//! LMI (23)'s infimal sampling rate for any number of outputs p, a proof that no λ below a
//! bound is feasible, and a point near the infimum (docs/math.md §7, "The limit of LMI (23)
//! itself"; for p = 1 the infimum is the closed form Σ_{t_i > 0} t_i of
//! [`crate::lmi::ObserverLmi::mode_bound`]).
//!
//! With 𝔄_γ = 𝔄 + (γ/2) I, V_u an orthonormal basis of its invariant subspace for the
//! eigenvalues with Re > 0 (𝔄_γ V_u = V_u A_u, k = dim V_u) and C_u = H2 V_u:
//!
//! ```text
//! LMI (23) feasible at (λ, γ)  ⇔  some R = Rᵀ ≻ 0 (p × p) has  λ W(R) − M(R) ≻ 0,
//!     M(R) = C_uᵀ R C_u,   W(R) A_u + A_uᵀ W(R) = M(R)   (a Lyapunov equation, −A_u Hurwitz)
//! λ⋆ = inf_R λ_max(W(R)⁻¹ M(R))
//! ```
//!
//! (Only if: the reduced LMI of §6 restricted to V_u; if: the regularized Riccati point below.)
//! λ⋆ is a generalized eigenvalue problem of size k in p(p + 1)/2 unknowns, minimized here by
//! the Dinkelbach-type iteration of Crouzeix, Ferland and Schaible (1985): at λ_j the small
//! SDP max t s.t. λ_j W(R) − M(R) ⪰ t W(R_{j−1}), R ⪰ 0, tr R = 1 gives R_j, and
//! λ_{j+1} = λ_max(W(R_j)⁻¹ M(R_j)). Scaled by W(R_{j−1}) it converged superlinearly (8 steps
//! to 10⁻¹⁰ on a random p = 2 system); scaled by I, linearly with ratio 0.7 (30 steps, 10⁻⁵).
//!
//! *Proof of infeasibility.* λ is refuted by S = Sᵀ ≻ 0 with C_u (λ V(S) − S) C_uᵀ ⪯ 0, where
//! A_u V + V A_uᵀ = S: then ⟨S, λ W(R) − M(R)⟩ = ⟨C_u (λV − S) C_uᵀ, R⟩ ≤ 0 for every R ⪰ 0,
//! which λ W(R) − M(R) ≻ 0 forbids. V ⪰ 0, so the same S refutes every smaller λ. S comes
//! from a small SDP and is checked by eigenvalues, never taken on the solver's word.
//!
//! *A point near λ⋆.* The stabilizing solution Z ≻ 0 of
//! 𝔄_γ Z + Z 𝔄_γᵀ − Z H2ᵀ R H2 Z + q I = 0 gives, for λ > λ_max(R^½ H2 Z H2ᵀ R^½) (which
//! tends to λ_max(W(R)⁻¹ M(R)) as q → 0), P1 = λ Z⁻¹ − H2ᵀ R H2 ≻ 0, P2 = R, R̄ = 0 and
//! Q̄ = −𝔄ᵀ H2ᵀ P2 + (λ − γ) H2ᵀ P2 (§6's elimination of Q̄), where LMI (23) is
//! Tᵀ diag(−λ Z⁻¹ q Z⁻¹, (γ − λ) P2) T ≺ 0. Its conditioning grows as 1/q, so the searches
//! use it as the coordinates of their next solve, not as their answer.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::error::Result;
use crate::linalg::{
    SylvesterOperator, care, matrix_sign, symmetric_eigenvalues, triangle_len, upper_index,
};
use crate::lmi::{LmiUnknowns, sym_from_vars};
use crate::rates::{DecayRate, SamplingRate};
use crate::sdp::{AffineSymMap, SdpProblem};

/// What is known of LMI (23)'s infimal λ at one γ.
#[derive(Clone, Debug)]
pub(crate) struct Infimum {
    /// A λ proven infeasible (with every smaller one) by a checked certificate S.
    pub lower: Option<f64>,
    /// λ_max(W(R)⁻¹ M(R)) at `weight`: the infimum is at most this.
    pub upper: f64,
    /// The output weight R (tr R = 1) attaining `upper`: P2's direction at the infimum.
    pub weight: DMatrix<f64>,
}

/// The restriction of LMI (23)'s reduced form to the unstable subspace of 𝔄_γ.
struct Unstable {
    /// C_u = H2 V_u (p × k).
    c_u: DMatrix<f64>,
    /// W(E_i) for the unit symmetric R of each unknown (upper triangle, column by column).
    w_basis: Vec<DMatrix<f64>>,
    /// M(E_i).
    m_basis: Vec<DMatrix<f64>>,
    /// The operator S ↦ V of A_u V + V A_uᵀ = S, factored once.
    adjoint: SylvesterOperator,
}

/// The symmetric solution Y of a Y + Y b = X for symmetric X (a Lyapunov operator), with
/// rounding's asymmetry removed; None when it fails.
fn symmetric_solution(op: &SylvesterOperator, x: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let y = op.solve(x).ok()?;
    Some((&y + y.transpose()) * 0.5)
}

/// λ_max(W⁻¹ M) for W ≻ 0 (infinite when W is not numerically positive definite).
fn generalized_max_eigenvalue(m: &DMatrix<f64>, w: &DMatrix<f64>) -> f64 {
    let Some(l_inv) = w.clone().cholesky().and_then(|c| c.l().try_inverse()) else {
        return f64::INFINITY;
    };
    let g = &l_inv * m * l_inv.transpose();
    symmetric_eigenvalues(&g)
        .ok()
        .and_then(|e| e.last().copied())
        .filter(|v| v.is_finite())
        .unwrap_or(f64::INFINITY)
}

/// Relative accuracy of the invariant subspace below which the restriction is refused.
const INVARIANCE_TOLERANCE: f64 = 1e-8;

impl Unstable {
    /// None when 𝔄_γ has no eigenvalue with Re > 0 (then λ⋆ = 0), or one too near the
    /// imaginary axis for the sign iteration, or the subspace is not accurately invariant.
    fn of(extended: &DMatrix<f64>, h2: &DMatrix<f64>, decay: DecayRate) -> Option<Self> {
        let n = extended.nrows();
        let p = h2.nrows();
        let a_gamma = extended + DMatrix::identity(n, n) * (0.5 * decay.get());
        let sign = matrix_sign(&a_gamma).ok()?;
        let k = ((n as f64 + sign.trace()) * 0.5).round();
        if k.is_nan() || k < 1.0 || k > n as f64 {
            return None;
        }
        let k = k as usize;
        // An orthonormal basis of the range of the spectral projector (I + S)/2.
        let projector = (DMatrix::identity(n, n) + &sign) * 0.5;
        let gram = &projector * projector.transpose();
        let eig = SymmetricEigen::try_new(gram, f64::EPSILON, 10_000 * n)?;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        let v_u = DMatrix::from_fn(n, k, |i, j| eig.eigenvectors[(i, order[j])]);
        let a_u = v_u.transpose() * &a_gamma * &v_u;
        let residual = (&a_gamma * &v_u - &v_u * &a_u).amax();
        if residual.is_nan() || residual > INVARIANCE_TOLERANCE * (1.0 + a_gamma.amax()) {
            return None;
        }
        let c_u = h2 * &v_u;
        // W A_u + A_uᵀ W = M is a Y + Y b = X with a = A_uᵀ, b = A_u.
        let lyapunov = SylvesterOperator::new(&a_u.transpose(), &a_u);
        let adjoint = SylvesterOperator::new(&a_u, &a_u.transpose());
        let mut w_basis = Vec::new();
        let mut m_basis = Vec::new();
        let mut e = vec![0.0; triangle_len(p)];
        for i in 0..e.len() {
            e[i] = 1.0;
            let m = c_u.transpose() * sym_from_vars(&e, 0, p) * &c_u;
            e[i] = 0.0;
            w_basis.push(symmetric_solution(&lyapunov, &m)?);
            m_basis.push(m);
        }
        Some(Self {
            c_u,
            w_basis,
            m_basis,
            adjoint,
        })
    }

    fn k(&self) -> usize {
        self.c_u.ncols()
    }

    fn p(&self) -> usize {
        self.c_u.nrows()
    }

    /// Σ_{i ≤ j} R_ij B_ij for the images B of the unit symmetric matrices (upper triangle).
    fn combine(basis: &[DMatrix<f64>], r: &DMatrix<f64>) -> DMatrix<f64> {
        let p = r.nrows();
        let (rows, cols) = basis.first().map_or((0, 0), |b| b.shape());
        let mut out = DMatrix::zeros(rows, cols);
        for j in 0..p {
            for i in 0..=j {
                out += &basis[upper_index(i, j)] * r[(i, j)];
            }
        }
        out
    }

    /// λ_max(W(R)⁻¹ M(R)).
    fn rate_of(&self, r: &DMatrix<f64>) -> f64 {
        let m = Self::combine(&self.m_basis, r);
        let w = Self::combine(&self.w_basis, r);
        generalized_max_eigenvalue(&m, &w)
    }

    /// The iteration's subproblem at λ: the R (tr R = 1, R ⪰ 0) maximizing the least
    /// eigenvalue of λ W(R) − M(R) relative to `scale` (W of the previous R). None when the
    /// solver does not claim a solution.
    fn best_weight_at(&self, lambda: f64, scale: &DMatrix<f64>) -> Result<Option<DMatrix<f64>>> {
        let (k, p) = (self.k(), self.p());
        let np = triangle_len(p);
        let t = np;
        let nv = np + 1;
        let mut problem = SdpProblem::new(nv);
        let mut c = vec![0.0; nv];
        c[t] = -1.0;
        problem.set_objective(c);
        problem.add_equality((0..p).map(|i| (upper_index(i, i), 1.0)).collect(), 1.0);
        let gap = AffineSymMap::from_linear(k, nv, &DMatrix::zeros(k, k), |x| {
            let r = sym_from_vars(&x[..np], 0, p);
            (Self::combine(&self.w_basis, &r) * lambda - Self::combine(&self.m_basis, &r))
                - scale * x[t]
        });
        problem.add_psd(gap);
        problem.add_psd(AffineSymMap::from_linear(
            p,
            nv,
            &DMatrix::zeros(p, p),
            |x| sym_from_vars(&x[..np], 0, p),
        ));
        let solution = problem.solve()?;
        if !solution.report.claims_solution() || solution.x.iter().any(|v| !v.is_finite()) {
            return Ok(None);
        }
        Ok(Some(sym_from_vars(&solution.x[..np], 0, p)))
    }

    /// Whether λ is refuted, up to rounding, by a certificate S (module doc), found by the small SDP
    /// min s s.t. s I − C_u (λ V(S) − S) C_uᵀ ⪰ 0, S ⪰ 0, tr S = 1, and checked: S is made
    /// positive definite (its eigenvalues clipped at 10⁻¹² of its trace), V(S) solved again,
    /// and the largest eigenvalue of C_u (λ V − S) C_uᵀ must be negative beyond rounding.
    fn refutes(&self, lambda: f64) -> Result<bool> {
        let (k, p) = (self.k(), self.p());
        let nk = triangle_len(k);
        let s_var = nk;
        let nv = nk + 1;
        let mut e = vec![0.0; nk];
        let mut v_basis = Vec::with_capacity(nk);
        for i in 0..nk {
            e[i] = 1.0;
            let Some(v) = symmetric_solution(&self.adjoint, &sym_from_vars(&e, 0, k)) else {
                return Ok(false);
            };
            e[i] = 0.0;
            v_basis.push(v);
        }
        let g_of = |s: &DMatrix<f64>, v: &DMatrix<f64>| {
            &self.c_u * (v * lambda - s) * self.c_u.transpose()
        };
        let mut problem = SdpProblem::new(nv);
        let mut c = vec![0.0; nv];
        c[s_var] = 1.0;
        problem.set_objective(c);
        problem.add_equality((0..k).map(|i| (upper_index(i, i), 1.0)).collect(), 1.0);
        problem.add_psd(AffineSymMap::from_linear(
            k,
            nv,
            &DMatrix::zeros(k, k),
            |x| sym_from_vars(&x[..nk], 0, k),
        ));
        problem.add_psd(AffineSymMap::from_linear(
            p,
            nv,
            &DMatrix::zeros(p, p),
            |x| {
                let s = sym_from_vars(&x[..nk], 0, k);
                let v = Self::combine(&v_basis, &s);
                DMatrix::identity(p, p) * x[s_var] - g_of(&s, &v)
            },
        ));
        let solution = problem.solve()?;
        if solution.x.iter().any(|v| !v.is_finite()) {
            return Ok(false);
        }
        let s = sym_from_vars(&solution.x[..nk], 0, k);
        let Some(eig) = SymmetricEigen::try_new(s, f64::EPSILON, 10_000 * k) else {
            return Ok(false);
        };
        let trace: f64 = eig.eigenvalues.iter().map(|v| v.max(0.0)).sum();
        if trace.is_nan() || trace <= 0.0 {
            return Ok(false);
        }
        let clipped = eig.eigenvalues.map(|v| v.max(1e-12 * trace));
        let s = &eig.eigenvectors * DMatrix::from_diagonal(&clipped) * eig.eigenvectors.transpose();
        let s = (&s + s.transpose()) * 0.5;
        let Some(v) = symmetric_solution(&self.adjoint, &s) else {
            return Ok(false);
        };
        let g = g_of(&s, &v);
        let Some(&g_max) = symmetric_eigenvalues(&g)?.last() else {
            return Ok(false);
        };
        // G ⪯ 0 may hold with equality in exact arithmetic: where the best R is singular (an
        // output combination that sees none of the modes S lives on), C_u V C_uᵀ and G share
        // an exact null direction, which rounding (and the SDP's 10⁻⁸ tolerance: G_max of
        // 10⁻¹¹–10⁻⁹ measured on `two-output`) turns into ±10⁻⁹ of G's scale.
        let rounding =
            REFUTATION_TOLERANCE * self.c_u.norm_squared() * (lambda * v.norm() + s.norm());
        Ok(g_max <= rounding)
    }
}

/// The relative slack of the refutation's check, G_max ≤ this × ‖C_u‖² (λ‖V‖ + ‖S‖).
const REFUTATION_TOLERANCE: f64 = 1e-8;

/// Steps of the iteration at most; each is one small SDP (k × k and p × p cones).
const WEIGHT_STEPS: usize = 30;

/// The relative gaps below the best λ found at which a refutation is sought, in turn.
const REFUTATION_GAPS: [f64; 4] = [1e-6, 1e-5, 1e-4, 1e-3];

/// LMI (23)'s infimal λ at γ (module doc): the best R found by the iteration, its
/// λ_max(W(R)⁻¹ M(R)) (an upper end), and the largest λ a checked certificate refutes (a
/// lower end). None when 𝔄_γ has no unstable eigenvalue, one near the imaginary axis, or an
/// unobservable one (no λ is feasible then).
pub(crate) fn infimum(
    extended: &DMatrix<f64>,
    h2: &DMatrix<f64>,
    decay: DecayRate,
) -> Result<Option<Infimum>> {
    let Some(unstable) = Unstable::of(extended, h2, decay) else {
        return Ok(None);
    };
    let p = unstable.p();
    let mut weight = DMatrix::identity(p, p) / p as f64;
    let mut upper = unstable.rate_of(&weight);
    if !upper.is_finite() {
        return Ok(None);
    }
    for _ in 0..WEIGHT_STEPS {
        if p == 1 {
            break;
        }
        let scale = Unstable::combine(&unstable.w_basis, &weight);
        let Some(r) = unstable.best_weight_at(upper, &scale)? else {
            break;
        };
        let next = unstable.rate_of(&r);
        if next.is_nan() || next >= upper {
            break;
        }
        let done = upper - next <= 1e-10 * upper;
        upper = next;
        weight = r;
        if done {
            break;
        }
    }
    let mut lower = None;
    for gap in REFUTATION_GAPS {
        let lambda = upper * (1.0 - gap);
        if unstable.refutes(lambda)? {
            lower = Some(lambda);
            break;
        }
    }
    Ok(Some(Infimum {
        lower,
        upper,
        weight,
    }))
}

/// The regularized Riccati point at λ with weight R (module doc), the q for it chosen so
/// that λ_max(R^½ H2 Z H2ᵀ R^½) lies about halfway between `inf.upper` and λ. None when no
/// such point is found (λ not above `inf.upper`, or the Riccati equation fails).
pub(crate) fn point_near(
    extended: &DMatrix<f64>,
    h2: &DMatrix<f64>,
    decay: DecayRate,
    inf: &Infimum,
    rate: SamplingRate,
) -> Option<LmiUnknowns> {
    let n = extended.nrows();
    let lambda = rate.get();
    if lambda.is_nan() || lambda <= inf.upper {
        return None;
    }
    let a_gamma_t = (extended + DMatrix::identity(n, n) * (0.5 * decay.get())).transpose();
    let r = &inf.weight;
    let r_inv = r.clone().try_inverse()?;
    let r_half = r.clone().cholesky()?.l();
    let riccati = |q: f64| -> Option<(DMatrix<f64>, f64)> {
        let z = care(
            &a_gamma_t,
            &h2.transpose(),
            &(DMatrix::identity(n, n) * q),
            &r_inv,
        )
        .ok()?;
        let rate =
            symmetric_eigenvalues(&(r_half.transpose() * h2 * &z * h2.transpose() * &r_half))
                .ok()?
                .last()
                .copied()?;
        Some((z, rate))
    };
    // λ_R(q) − upper grows about linearly in q (measured on `two-output` and Example 1): one
    // secant step from q₀ aims halfway, then halving until λ_R(q) < λ.
    let target = inf.upper + 0.5 * (lambda - inf.upper);
    let q0 = 1e-3 * (1.0 + extended.amax());
    let (_, rate0) = riccati(q0)?;
    let mut q = if rate0 > inf.upper {
        q0 * ((target - inf.upper) / (rate0 - inf.upper)).min(1.0)
    } else {
        q0
    };
    for _ in 0..20 {
        let (z, rate_q) = riccati(q)?;
        if rate_q < lambda {
            let z_inv = z.try_inverse()?;
            let p2 = r.clone();
            let p1 = &z_inv * lambda - h2.transpose() * &p2 * h2;
            let p1 = (&p1 + p1.transpose()) * 0.5;
            let q_bar = -(extended.transpose() * h2.transpose() * &p2)
                + h2.transpose() * &p2 * (lambda - decay.get());
            return Some(LmiUnknowns {
                p1,
                p2,
                q_bar,
                r_bar: DMatrix::zeros(r.nrows(), r.nrows()),
            });
        }
        q *= 0.5;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lmi::ObserverLmi;
    use crate::scenario::Scenario;

    fn design(text: &str) -> crate::design::Design {
        let (_, m) = Scenario::from_json(text).expect("preset");
        crate::design::design(&m).expect("design")
    }

    fn two_output() -> crate::design::Design {
        design(include_str!("../../../assets/presets/two-output.json"))
    }

    #[test]
    fn two_output_infimum_is_1_plus_4_gamma_refuted_just_below_and_not_above() {
        let d = two_output();
        for g in [0.02, 0.1133, 0.3] {
            let decay = DecayRate(g);
            let inf = infimum(&d.extended, &d.h2, decay)
                .expect("runs")
                .expect("unstable modes");
            assert!(
                (inf.upper - (1.0 + 4.0 * g)).abs() <= 1e-9 * inf.upper,
                "{}",
                inf.upper
            );
            let lower = inf.lower.expect("refuted just below");
            assert!(
                lower < inf.upper && lower >= inf.upper * (1.0 - 1e-5),
                "{lower}"
            );
            // A certificate must never refute a feasible λ.
            let unstable = Unstable::of(&d.extended, &d.h2, decay).expect("restriction");
            assert!(!unstable.refutes(inf.upper * (1.0 + 1e-3)).expect("runs"));
            assert!(!unstable.refutes(inf.upper * 1.5).expect("runs"));
        }
    }

    #[test]
    fn example1_infimum_by_generalized_eigenvalues_is_the_closed_form_1_6_plus_3_gamma() {
        let d = design(include_str!("../../../assets/presets/example1.json"));
        let lmi = ObserverLmi::new(&d);
        for g in [0.02, 0.1] {
            let decay = DecayRate(g);
            let inf = infimum(&d.extended, &d.h2, decay)
                .expect("runs")
                .expect("unstable modes");
            assert!((inf.upper - (1.6 + 3.0 * g)).abs() <= 1e-9, "{}", inf.upper);
            assert!((inf.upper - lmi.mode_bound(decay)).abs() <= 1e-8);
            assert!(inf.lower.expect("refuted") < inf.upper);
        }
    }

    /// (𝔄, H2) with n = 5, p = 2: the entries of numpy's default_rng(3) normal draws,
    /// rounded to 3 digits; eigenvalues −3.544, 1.976 ± 0.573i, 0.406, −0.300.
    fn random_two_output() -> (DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(
            5,
            5,
            &[
                2.041, -2.556, 0.418, -0.568, -0.453, -0.216, -2.02, -0.232, -0.865, 3.323, 0.226,
                -0.353, -0.281, -0.668, -1.055, -0.391, 0.482, -0.239, 0.958, -0.2, 0.024, 1.546,
                0.545, -0.505, -0.183,
            ],
        );
        let h = DMatrix::from_row_slice(
            2,
            5,
            &[
                0.541, 1.935, -0.27, -0.244, 1.002, -0.886, -0.292, 0.883, 0.58, 0.092,
            ],
        );
        (a, h)
    }

    #[test]
    fn random_two_output_infimum_matches_a_cvxpy_bisection_and_certifies_just_above() {
        let (a, h) = random_two_output();
        let decay = DecayRate(0.1);
        let inf = infimum(&a, &h, decay)
            .expect("runs")
            .expect("unstable modes");
        // The same generalized eigenvalue problem bisected with CVXPY + Clarabel (Python,
        // /tmp-free: 50 halvings of max t s.t. λ W(R) − M(R) ⪰ t I, R ⪰ 0, tr R = 1), which
        // needed an R far from I/2 (0.397, 0.393; 0.393, 0.603).
        assert!((inf.upper - 4.508589190).abs() <= 1e-6, "{}", inf.upper);
        assert!(inf.lower.expect("refuted") >= inf.upper * (1.0 - 1e-5));
        // Above it, LMI (23) itself certifies, posed in the Riccati point's coordinates (a
        // plain CVXPY solve of LMI (23) there ends "infeasible_inaccurate"; 10⁻³ below the
        // infimum it ends "infeasible").
        let abscissa = crate::linalg::spectral_abscissa(&a).expect("eigenvalues");
        let lmi = ObserverLmi::of_matrices(a.clone(), h.clone(), abscissa);
        let rate = SamplingRate(inf.upper * (1.0 + 2.5e-4));
        let point = point_near(&a, &h, decay, &inf, rate).expect("a Riccati point");
        let framed = lmi.in_coordinates_near(&point).expect("coordinates");
        let attempt = framed.solve(rate, decay, 1e-3).expect("runs");
        assert!(attempt.certified, "{:?}", attempt.solver.status);
    }
}
