//! Linear matrix inequalities solved with clarabel (through `sdp.rs`) and checked afterwards
//! by eigenvalues of the returned point, never taken on the solver's word.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::ipm::{IpmBlock, IpmProblem, IpmStatus};
use crate::linalg::{symmetric_eigenvalues, triangle_len, upper_index};
use crate::rates::{DecayRate, SamplingRate};
use crate::sdp::{
    AffineSymMap, SdpProblem, SolverOptions, SolverReport, SolverStatus, Termination,
};

/// The symmetric matrix whose upper triangle (column by column) is `x[offset..]`.
pub(crate) fn sym_from_vars(x: &[f64], offset: usize, n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| {
        let (a, b) = if i <= j { (i, j) } else { (j, i) };
        x[offset + upper_index(a, b)]
    })
}

/// Linear functional on the variables giving trace of the symmetric block at `offset`.
fn trace_objective(n_vars: usize, offset: usize, n: usize) -> Vec<f64> {
    let mut c = vec![0.0; n_vars];
    for j in 0..n {
        c[offset + upper_index(j, j)] = 1.0;
    }
    c
}

/// Result of the decay-rate LMI for ẋ = A x.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LyapunovCertificate {
    /// The LMI held at the returned point, checked by eigenvalues (not the solver's status).
    pub certified: bool,
    /// P (row-major rows), present when the solver returned a point.
    pub p: Option<Vec<Vec<f64>>>,
    /// max eig(AᵀP + PA + 2βP) at the returned point; ≤ −margin/2 is required.
    pub lmi_max_eigenvalue: Option<f64>,
    /// min eig(P); ≥ 1/2 is required (the SDP asks P ⪰ I, which only fixes the scale).
    pub p_min_eigenvalue: Option<f64>,
    pub margin: f64,
    pub solver: SolverReport,
}

/// Finds P ⪰ I with AᵀP + PA + 2βP ⪯ −margin·I, minimizing trace P (which keeps P bounded),
/// i.e. a certificate that ‖x(t)‖ decays at least like e^{−βt}. Feasible exactly when
/// β < −max Re eig(A) (for margin → 0).
pub fn lyapunov_decay_certificate(
    a: &DMatrix<f64>,
    decay: f64,
    margin: f64,
) -> Result<LyapunovCertificate> {
    let n = a.nrows();
    if a.ncols() != n || n == 0 {
        return Err(CoreError::Shape {
            field: "A".into(),
            expected: "a non-empty square matrix".into(),
            got: format!("{}×{}", a.nrows(), a.ncols()),
        });
    }
    if !decay.is_finite() || !margin.is_finite() || margin < 0.0 || a.iter().any(|x| !x.is_finite())
    {
        return Err(CoreError::Invalid {
            field: "A, decay, margin".into(),
            message: "must be finite (margin ≥ 0)".into(),
        });
    }
    let n_vars = triangle_len(n);
    let lyap = |x: &[f64]| {
        let p = sym_from_vars(x, 0, n);
        a.transpose() * &p + &p * a + &p * (2.0 * decay)
    };
    let mut problem = SdpProblem::new(n_vars);
    problem.set_objective(trace_objective(n_vars, 0, n));
    // −(AᵀP + PA + 2βP) − margin·I ⪰ 0
    let neg_eye = -DMatrix::identity(n, n) * margin;
    problem.add_psd(AffineSymMap::from_linear(n, n_vars, &neg_eye, |x| -lyap(x)));
    // P − I ⪰ 0
    problem.add_psd(AffineSymMap::from_linear(
        n,
        n_vars,
        &-DMatrix::identity(n, n),
        |x| sym_from_vars(x, 0, n),
    ));
    let solution = problem.solve()?;
    let report = solution.report;
    if !report.claims_solution() {
        return Ok(LyapunovCertificate {
            certified: false,
            p: None,
            lmi_max_eigenvalue: None,
            p_min_eigenvalue: None,
            margin,
            solver: report,
        });
    }
    let p = sym_from_vars(&solution.x, 0, n);
    let (Some(&lmi_max), Some(&p_min)) = (
        symmetric_eigenvalues(&lyap(&solution.x))?.last(),
        symmetric_eigenvalues(&p)?.first(),
    ) else {
        return Err(CoreError::numerical("Lyapunov certificate: no eigenvalues"));
    };
    Ok(LyapunovCertificate {
        certified: certifies(lmi_max, p_min, margin),
        p: Some(crate::scenario::rows_of(&p)),
        lmi_max_eigenvalue: Some(lmi_max),
        p_min_eigenvalue: Some(p_min),
        margin,
        solver: report,
    })
}

// ------------------------------------------------------------------------------------------
// LMI (23): synthesis of the hybrid observer (Q, W)
// ------------------------------------------------------------------------------------------

/// Where each unknown of LMI (23) sits in the SDP's variable vector:
/// P1 (sym n), P2 (sym p), Q̄ (n × p, column-major), R̄ (p × p, column-major).
#[derive(Clone, Copy, Debug)]
struct Layout {
    n: usize,
    p: usize,
}

impl Layout {
    fn p2(&self) -> usize {
        triangle_len(self.n)
    }
    fn q_bar(&self) -> usize {
        self.p2() + triangle_len(self.p)
    }
    fn r_bar(&self) -> usize {
        self.q_bar() + self.n * self.p
    }
    fn len(&self) -> usize {
        self.r_bar() + self.p * self.p
    }
    fn unpack(&self, x: &[f64]) -> LmiUnknowns {
        let (n, p) = (self.n, self.p);
        LmiUnknowns {
            p1: sym_from_vars(x, 0, n),
            p2: sym_from_vars(x, self.p2(), p),
            q_bar: DMatrix::from_column_slice(n, p, &x[self.q_bar()..self.q_bar() + n * p]),
            r_bar: DMatrix::from_column_slice(p, p, &x[self.r_bar()..self.r_bar() + p * p]),
        }
    }
}

/// The unknowns of LMI (23).
#[derive(Clone, Debug)]
pub struct LmiUnknowns {
    /// P1 = P1ᵀ ≻ 0 (n × n)
    pub p1: DMatrix<f64>,
    /// P2 = P2ᵀ ≻ 0 (p × p)
    pub p2: DMatrix<f64>,
    /// Q̄ = P1 Q (n × p)
    pub q_bar: DMatrix<f64>,
    /// R̄ = P2 R = P2 (W + H2 Q) (p × p)
    pub r_bar: DMatrix<f64>,
}

impl LmiUnknowns {
    /// Q = P1⁻¹ Q̄ and W = P2⁻¹ R̄ − H2 Q.
    pub fn observer(&self, h2: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
        let q = self.p1.clone().cholesky()?.solve(&self.q_bar);
        let r = self.p2.clone().cholesky()?.solve(&self.r_bar);
        let w = r - h2 * &q;
        (q.iter().chain(w.iter()).all(|v| v.is_finite())).then_some((q, w))
    }
}

/// The block matrix of LMI (23) [eq:23] at (λ, γ):
///
/// ```text
/// [[ He(P1 𝔄 − Q̄ H2) + γ P1 ,  −𝔄ᵀ H2ᵀ P2 + H2ᵀ R̄ᵀ − Q̄ ],
///  [          •              ,   He(R̄) + (γ − λ) P2     ]]
/// ```
///
/// which equals He(P M) + γ P + λ (Nᵀ P N − P) for P = diag(P1, P2) (docs/math.md §6; a
/// test rebuilds it that way).
pub fn observer_lmi_matrix(
    extended: &DMatrix<f64>,
    h2: &DMatrix<f64>,
    u: &LmiUnknowns,
    rate: SamplingRate,
    decay: DecayRate,
) -> DMatrix<f64> {
    lmi_block(extended, h2, u, decay.get(), rate.get())
}

/// [`observer_lmi_matrix`] with bare coefficients: the assembly evaluates it at γ = λ = 0.
fn lmi_block(
    extended: &DMatrix<f64>,
    h2: &DMatrix<f64>,
    u: &LmiUnknowns,
    gamma: f64,
    lambda: f64,
) -> DMatrix<f64> {
    let (n, p) = (extended.nrows(), h2.nrows());
    let a11 = &u.p1 * extended - &u.q_bar * h2;
    let b11 = &a11 + a11.transpose() + &u.p1 * gamma;
    let b12 = -(extended.transpose() * h2.transpose() * &u.p2)
        + h2.transpose() * u.r_bar.transpose()
        - &u.q_bar;
    let b22 = &u.r_bar + u.r_bar.transpose() + &u.p2 * (gamma - lambda);
    let mut out = DMatrix::zeros(n + p, n + p);
    out.view_mut((0, 0), (n, n)).copy_from(&b11);
    out.view_mut((0, n), (n, p)).copy_from(&b12);
    out.view_mut((n, 0), (p, n)).copy_from(&b12.transpose());
    out.view_mut((n, n), (p, p)).copy_from(&b22);
    out
}

/// Eigenvalue check of a returned point.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Certificate {
    /// max eig of the LMI block matrix at the returned point; must be ≤ −margin/2 (< 0).
    pub lmi_max_eigenvalue: f64,
    /// min eig of P = diag(P1, P2); the SDP asks P ⪰ I, the check accepts ≥ 1/2 (any P ≻ 0
    /// certifies; reduced-accuracy solves land slightly below 1).
    pub p_min_eigenvalue: f64,
    pub p_max_eigenvalue: f64,
    /// cond(P) = λ_max(P)/λ_min(P): the constant of E‖χ̃(t)‖² ≤ cond(P) e^{−γt} ‖χ̃(0)‖² [eq:27a];
    /// absent when P is not positive definite.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition_number: Option<f64>,
}

impl Certificate {
    /// The one certification predicate: the LMI holds with half its margin at the point and
    /// P is safely positive definite.
    pub fn certifies(&self, margin: f64) -> bool {
        certifies(self.lmi_max_eigenvalue, self.p_min_eigenvalue, margin)
    }
}

/// The one certification predicate of every LMI here: the largest eigenvalue of the LMI at
/// the point is negative with at least half the margin asked of the SDP, and P ≻ 0 safely.
fn certifies(lmi_max_eigenvalue: f64, p_min_eigenvalue: f64, margin: f64) -> bool {
    lmi_max_eigenvalue < 0.0
        && lmi_max_eigenvalue <= -0.5 * margin
        && p_min_eigenvalue >= P_MIN_ACCEPTED
}

/// One SDP solve of LMI (23) and the check of its point.
#[derive(Clone, Debug)]
pub struct LmiAttempt {
    pub certified: bool,
    pub unknowns: Option<LmiUnknowns>,
    /// (Q, W) recovered from the point, when it has one.
    pub observer: Option<(DMatrix<f64>, DMatrix<f64>)>,
    pub certificate: Option<Certificate>,
    pub solver: SolverReport,
}

/// Smallest eigenvalue of P accepted by the check. P ⪰ I only fixes the scale of a
/// homogeneous LMI: the certificate needs P ≻ 0, and a solve at reduced accuracy
/// (clarabel's `AlmostSolved`) returns λ_min(P) = 1 − O(1e-5).
pub const P_MIN_ACCEPTED: f64 = 0.5;

/// Name of the dense interior-point method (`ipm.rs`) in solver reports.
pub const IPM_NAME: &str = "sporadic-ipm";

/// The largest n + p whose feasibility solves go to `ipm.rs` rather than clarabel.
pub const IPM_MAX_DIMENSION: usize = 12;

/// A placeholder report for a point checked inside a solve (replaced by the solve's own).
fn unsolved_ipm_report() -> SolverReport {
    SolverReport {
        solver: IPM_NAME.to_string(),
        solver_version: env!("CARGO_PKG_VERSION").to_string(),
        status: SolverStatus::Unsolved,
        iterations: 0,
        primal_residual: None,
        dual_residual: None,
        objective: None,
        dual_objective: f64::NAN,
        solve_time: 0.0,
        linear_solver: None,
        termination: Termination::Converged,
    }
}

/// How the homogeneous LMI is made well posed; shown with every result.
pub const NORMALIZATION: &str = "P1 ⪰ I, P2 ⪰ I (fixes the scale of the homogeneous LMI); LMI(23) ⪯ −ε·I (strictness margin ε); no objective (feasibility: clarabel stops at its first iterate with residuals below 1e-6 and κ/τ ≤ 1 when that point certifies, else it converges to its 1e-8 tolerances); for n + p ≤ 12 the searches' probes instead maximize t subject to −LMI(23) ⪰ t·I, P ⪰ t·I, (P2)₁₁ = 1 by a dense interior-point method stopped at its first iterate whose scaled point certifies; searches pose it in the coordinates of their last certified point (P' ⪰ I there) and check every point in the design's";

/// LMI (23) for one design, assembled once: its γ- and λ-dependent parts are kept apart, so
/// every solve in a bisection or a curve only recombines evaluated columns.
#[derive(Clone, Debug)]
pub struct ObserverLmi {
    layout: Layout,
    extended: DMatrix<f64>,
    h2: DMatrix<f64>,
    /// LMI at γ = λ = 0.
    base: AffineSymMap,
    /// ∂LMI/∂γ = diag(P1, P2).
    gamma_part: AffineSymMap,
    /// ∂LMI/∂λ = −diag(0, P2).
    lambda_part: AffineSymMap,
    p1_minus_identity: AffineSymMap,
    p2_minus_identity: AffineSymMap,
    /// The coordinates (T1, T2) the SDP is posed in, when not the design's own
    /// ([`Self::in_coordinates`]); `extended` and `h2` stay the design's, for the check.
    frame: Option<(DMatrix<f64>, DMatrix<f64>)>,
    /// max Re eig 𝔄.
    pub extended_abscissa: f64,
    /// The eigenvalues of 𝔄 as (Re μ, how many eigenvalues have it), one entry per cluster
    /// of computed eigenvalues (`linalg::eigenvalue_clusters`, whose means are accurate
    /// where single eigenvalues of a Jordan block are not); empty if they failed.
    modes: Vec<(f64, usize)>,
}

impl ObserverLmi {
    pub fn new(design: &crate::design::Design) -> Self {
        Self {
            modes: modes_of(&design.extended),
            ..Self::of_matrices(
                design.extended.clone(),
                design.h2.clone(),
                design.extended_abscissa,
            )
        }
    }

    /// LMI (23) for (𝔄, H2) = (`extended`, `h2`).
    pub(crate) fn of_matrices(
        extended: DMatrix<f64>,
        h2: DMatrix<f64>,
        extended_abscissa: f64,
    ) -> Self {
        let layout = Layout {
            n: extended.nrows(),
            p: h2.nrows(),
        };
        let (n, p) = (layout.n, layout.p);
        let d = n + p;
        let nv = layout.len();
        let zero = DMatrix::zeros(d, d);
        let base = AffineSymMap::from_linear(d, nv, &zero, |x| {
            lmi_block(&extended, &h2, &layout.unpack(x), 0.0, 0.0)
        });
        let gamma_part = AffineSymMap::from_linear(d, nv, &zero, |x| {
            let u = layout.unpack(x);
            crate::linalg::block_diag(&[&u.p1, &u.p2])
        });
        let lambda_part = AffineSymMap::from_linear(d, nv, &zero, |x| {
            let u = layout.unpack(x);
            -crate::linalg::block_diag(&[&DMatrix::zeros(n, n), &u.p2])
        });
        let p1_minus_identity =
            AffineSymMap::from_linear(n, nv, &-DMatrix::identity(n, n), |x| sym_from_vars(x, 0, n));
        let p2_minus_identity = AffineSymMap::from_linear(p, nv, &-DMatrix::identity(p, p), |x| {
            sym_from_vars(x, layout.p2(), p)
        });
        Self {
            layout,
            extended,
            h2,
            base,
            gamma_part,
            lambda_part,
            p1_minus_identity,
            p2_minus_identity,
            frame: None,
            extended_abscissa,
            modes: Vec::new(),
        }
    }

    /// LMI (23) in the coordinates χ̃₁' = T1 χ̃₁, χ̃₂' = T2 χ̃₂ (docs/math.md §6): the same LMI
    /// for (T1 𝔄 T1⁻¹, T2 H2 T1⁻¹), whose unknowns map back by
    /// P1 = T1ᵀ P1' T1, P2 = T2ᵀ P2' T2, Q̄ = T1ᵀ Q̄' T2, R̄ = T2ᵀ R̄' T2 (a congruence of the
    /// LMI by diag(T1, T2), so feasibility is the same). None when T1 or T2 is singular.
    fn in_coordinates(&self, t1: DMatrix<f64>, t2: DMatrix<f64>) -> Option<Self> {
        let t1_inv = t1.clone().try_inverse()?;
        let extended = &t1 * &self.extended * &t1_inv;
        let h2 = &t2 * &self.h2 * &t1_inv;
        if extended.iter().chain(h2.iter()).any(|v| !v.is_finite()) {
            return None;
        }
        let posed = Self::of_matrices(extended, h2, self.extended_abscissa);
        Some(Self {
            extended: self.extended.clone(),
            h2: self.h2.clone(),
            frame: Some((t1, t2)),
            modes: self.modes.clone(),
            ..posed
        })
    }

    /// This LMI posed in the coordinates in which a certified point (P1, P2) is the identity:
    /// T1ᵀT1 = P1/s and T2ᵀT2 = P2/s (Cholesky), s the least eigenvalue of diag(P1, P2). Near
    /// the boundary of the feasible set the certified P are badly conditioned (cond 10⁷ for
    /// `two-output`) and the solver stalls in the design's coordinates; in these, the
    /// normalization P' ⪰ I is centred on a known solution (P ⪰ P_certified/s), the SDP is
    /// well scaled, and its points still map to the design's coordinates, where they are
    /// checked. Measured on `two-output`, γ = 0.1: λ = 1.41 and 1.42 certify in 9–10
    /// iterations in the coordinates of λ = 1.43's point, where the design's stall.
    pub(crate) fn in_coordinates_of(&self, certified: &LmiUnknowns) -> Option<Self> {
        let p_min = symmetric_eigenvalues(&certified.p1)
            .ok()?
            .into_iter()
            .chain(symmetric_eigenvalues(&certified.p2).ok()?)
            .reduce(f64::min)?;
        if !(p_min > 0.0 && p_min.is_finite()) {
            return None;
        }
        let factor = |p: &DMatrix<f64>| Some((p / p_min).cholesky()?.l().transpose());
        self.in_coordinates(factor(&certified.p1)?, factor(&certified.p2)?)
    }

    /// [`Self::in_coordinates_of`] for a point on the boundary of P ⪰ 0, the single SDP's
    /// optimum (P1 ⪰ 0 there: λ_min(P1) = 1e-8–1e-6 against λ_max ≈ 450 on Example 1, and
    /// down to −5e-7 at reduced accuracy): when P's Cholesky factor fails it is shifted to
    /// P + σ I with λ_min = 1e-9·λ_max, if λ_min ≥ −1e-6·λ_max (None beyond: not a point on
    /// the boundary). Only the coordinates change, not what is checked.
    pub(crate) fn in_coordinates_near(&self, point: &LmiUnknowns) -> Option<Self> {
        if let Some(posed) = self.in_coordinates_of(point) {
            return Some(posed);
        }
        let shifted = |p: &DMatrix<f64>| -> Option<DMatrix<f64>> {
            let e = symmetric_eigenvalues(p).ok()?;
            let (&lo, &hi) = (e.first()?, e.last()?);
            let sigma = (1e-9 * hi - lo).max(0.0);
            (sigma.is_finite() && hi > 0.0 && lo >= -1e-6 * hi)
                .then(|| p + DMatrix::identity(p.nrows(), p.ncols()) * sigma)
        };
        let regular = LmiUnknowns {
            p1: shifted(&point.p1)?,
            p2: shifted(&point.p2)?,
            ..point.clone()
        };
        self.in_coordinates_of(&regular)
    }

    /// The unknowns of a solver's point, in the design's coordinates.
    fn unknowns_of(&self, x: &[f64]) -> LmiUnknowns {
        let u = self.layout.unpack(x);
        let Some((t1, t2)) = &self.frame else {
            return u;
        };
        let (t1t, t2t) = (t1.transpose(), t2.transpose());
        LmiUnknowns {
            p1: &t1t * &u.p1 * t1,
            p2: &t2t * &u.p2 * t2,
            q_bar: &t1t * &u.q_bar * t2,
            r_bar: &t2t * &u.r_bar * t2,
        }
    }

    /// (𝔄, H2) in the design's coordinates.
    pub(crate) fn matrices(&self) -> (&DMatrix<f64>, &DMatrix<f64>) {
        (&self.extended, &self.h2)
    }

    /// p, the number of outputs.
    pub(crate) fn outputs(&self) -> usize {
        self.layout.p
    }

    /// n + p, the size of LMI (23).
    pub fn dimension(&self) -> usize {
        self.layout.n + self.layout.p
    }

    /// The work of one solve in units of a solve of the paper's Example 1 (n + p = 9)
    /// ([`solve_weight`] of n + p).
    pub fn solve_weight(&self) -> f64 {
        solve_weight(self.dimension())
    }

    /// A lower bound on the λ at which LMI (23) is feasible, from all the modes of 𝔄
    /// (docs/math.md §7): with t_i = γ + 2 Re μ_i over the eigenvalues μ_i of 𝔄,
    /// λ > max(max t_i, (1/p) Σ_{t_i > 0} t_i). For p = 1 it is the infimum itself: LMI (23)
    /// is feasible for every larger λ when the unstable modes are observable. Less 10⁻⁹ of
    /// itself for the rounding of the eigenvalues' means; at least the necessary bound.
    pub fn mode_bound(&self, decay: DecayRate) -> f64 {
        bound_from_modes(&self.modes, self.layout.p, decay).max(self.necessary_sampling_rate(decay))
    }

    /// The bound every (Q, W) obeys: λ ≥ γ + 2 max Re eig 𝔄 (docs/math.md §7), clamped at 0.
    pub fn necessary_sampling_rate(&self, decay: DecayRate) -> f64 {
        necessary_rate(self.extended_abscissa, decay)
    }

    /// Feasibility SDP at (λ, γ) with margin ε by clarabel, and the eigenvalue check of its
    /// point: the design `synth` shows. Its point is the first certifying iterate of the
    /// feasibility SDP, which on Example 1 is far better conditioned than the dense method's
    /// (cond P 6.5e5 against 1.9e7, W −241 against −3089 at (2, 0.1)), and the exact-rate
    /// optimizer and the renewal roots start from it.
    pub fn solve(&self, rate: SamplingRate, decay: DecayRate, margin: f64) -> Result<LmiAttempt> {
        let options = SolverOptions {
            dense_ipm: false,
            ..SolverOptions::default()
        };
        self.solve_with(rate, decay, margin, &options)
    }

    /// A search's probe at (λ, γ): for n + p ≤ [`IPM_MAX_DIMENSION`] by the dense
    /// interior-point method (`ipm.rs`, about twice as fast on Example 1), else
    /// [`Self::solve`]. Only the verdict and, at a search's answer, the point are used; the
    /// point is checked like any other.
    pub fn probe(&self, rate: SamplingRate, decay: DecayRate, margin: f64) -> Result<LmiAttempt> {
        self.solve_with(rate, decay, margin, &SolverOptions::default())
    }

    /// [`Self::solve`] with other solver settings (the searches' retries).
    pub(crate) fn solve_with(
        &self,
        rate: SamplingRate,
        decay: DecayRate,
        margin: f64,
        options: &SolverOptions,
    ) -> Result<LmiAttempt> {
        if options.dense_ipm && self.dimension() <= IPM_MAX_DIMENSION {
            return self.solve_by_ipm(rate, decay, margin);
        }
        // Stopped at the first feasible iterate when that point certifies (sdp.rs): the
        // certificate is the check, not the solver's convergence.
        self.feasibility_problem(rate, decay, margin)
            .solve_feasibility(options, |solution| {
                let attempt = self.attempt_of(solution, rate, decay, margin)?;
                let certified = attempt.certified;
                Ok((attempt, certified))
            })
    }

    /// LMI (23) at (λ, γ) as the homogeneous max-margin SDP of `ipm.rs`: maximize t subject
    /// to −LMI(x) − t I ⪰ 0, P1 − t I ⪰ 0, P2 − t I ⪰ 0, with (P2)₁₁ = 1 fixing the scale
    /// (P2 ≻ 0, so every solution scales to one). Strictly feasible for every (λ, γ), and t
    /// is bounded (t ≤ (P2)₁₁ = 1); t > 0 exactly when LMI (23) is strictly feasible, and
    /// then x·max(1, ε)/t has P ⪰ I and LMI ⪯ −ε I: the clarabel formulation's feasible set.
    /// P1 is not bounded (a solve run to convergence may drift to a huge P1, whose check then
    /// fails), but a probe only needs the first certifying iterate or the optimum's sign.
    /// (Normalized by 1 ≤ tr P ≤ 2 instead, the optimum below λ_min is −10⁻⁹ rather than
    /// −10⁻⁵…−10⁻², and Example 1's curve took 299 solves instead of 85.) The variables y
    /// are x without (P2)₁₁, then t.
    fn margin_problem(&self, rate: SamplingRate, decay: DecayRate) -> IpmProblem {
        let nv = self.layout.len();
        let fixed = self.layout.p2();
        let t_var = nv - 1;
        let y_of = |v: usize| if v < fixed { v } else { v - 1 };
        let neg_lmi = AffineSymMap::combination(&[
            (-1.0, &self.base),
            (-decay.get(), &self.gamma_part),
            (-rate.get(), &self.lambda_part),
        ]);
        // Slack S(x) − t I = C − Σ y_i F_i: C = S_fixed, F_v = −S_v, F_t = I.
        let block = |map: &AffineSymMap| {
            let d = map.dim();
            let mut constant = vec![0.0; d * d];
            let mut columns = Vec::new();
            for v in 0..nv {
                let Some(col) = map.dense_column(v) else {
                    continue;
                };
                if v == fixed {
                    constant = col;
                } else {
                    columns.push((y_of(v), col.into_iter().map(|c| -c).collect()));
                }
            }
            let mut eye = vec![0.0; d * d];
            for i in 0..d {
                eye[i + i * d] = 1.0;
            }
            columns.push((t_var, eye));
            IpmBlock {
                dim: d,
                constant,
                columns,
            }
        };
        let mut objective = vec![0.0; nv];
        objective[t_var] = 1.0;
        IpmProblem {
            objective,
            blocks: vec![
                block(&neg_lmi),
                block(&self.p1_minus_identity),
                block(&self.p2_minus_identity),
            ],
            stop_at_negative_optimum: true,
        }
    }

    /// The posed unknowns x of an iterate y of [`Self::margin_problem`], scaled by
    /// max(1, ε)/t when t > 0 (P ⪰ I, LMI ⪯ −ε I if the iterate is feasible).
    fn point_of_margin_iterate(&self, y: &[f64], margin: f64) -> Vec<f64> {
        let nv = self.layout.len();
        let fixed = self.layout.p2();
        let t = y[nv - 1];
        let scale = if t > 0.0 { margin.max(1.0) / t } else { 1.0 };
        (0..nv)
            .map(|v| match v.cmp(&fixed) {
                std::cmp::Ordering::Less => y[v] * scale,
                std::cmp::Ordering::Equal => scale,
                std::cmp::Ordering::Greater => y[v - 1] * scale,
            })
            .collect()
    }

    /// A probe by the dense interior-point method of `ipm.rs` on [`Self::margin_problem`]:
    /// stopped at the first iterate with t > 0 whose scaled point certifies; otherwise its
    /// last point, checked. Statuses as clarabel's: `CallbackTerminated` for the early stop,
    /// `Solved` for convergence (t* ≈ 0 near λ_min), `PrimalInfeasible` for a negative
    /// optimum (both objectives below 0 with residuals ≤ 10⁻⁶: no strictly feasible point),
    /// `MaxIterations` and `NumericalError` for no answer (the searches then retry with
    /// clarabel).
    fn solve_by_ipm(
        &self,
        rate: SamplingRate,
        decay: DecayRate,
        margin: f64,
    ) -> Result<LmiAttempt> {
        let start = web_time::Instant::now();
        let problem = self.margin_problem(rate, decay);
        let t_var = self.layout.len() - 1;
        let mut accepted: Option<LmiAttempt> = None;
        let outcome = problem.solve(|y| {
            // t > 0 (NaN is not): only then is the scaled point a candidate.
            if y[t_var].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return Ok(false);
            }
            let x = self.point_of_margin_iterate(y, margin);
            if x.iter().any(|v| !v.is_finite()) {
                return Ok(false);
            }
            let attempt = self.check_point(
                self.unknowns_of(&x),
                unsolved_ipm_report(),
                rate,
                decay,
                margin,
            )?;
            let certified = attempt.certified;
            if certified {
                accepted = Some(attempt);
            }
            Ok(certified)
        })?;
        let status = match outcome.status {
            IpmStatus::Stopped => SolverStatus::CallbackTerminated,
            IpmStatus::Converged => SolverStatus::Solved,
            IpmStatus::NegativeOptimum => SolverStatus::PrimalInfeasible,
            IpmStatus::MaxIterations => SolverStatus::MaxIterations,
            IpmStatus::NumericalError => SolverStatus::NumericalError,
        };
        let report = SolverReport {
            solver: IPM_NAME.to_string(),
            solver_version: env!("CARGO_PKG_VERSION").to_string(),
            status,
            iterations: outcome.iterations,
            primal_residual: Some(outcome.primal_residual).filter(|v| v.is_finite()),
            dual_residual: Some(outcome.dual_residual).filter(|v| v.is_finite()),
            objective: Some(outcome.dual_objective).filter(|v| v.is_finite()),
            dual_objective: outcome.primal_objective,
            solve_time: start.elapsed().as_secs_f64(),
            linear_solver: None,
            termination: if outcome.status == IpmStatus::Stopped {
                Termination::Feasible
            } else {
                Termination::Converged
            },
        };
        if let Some(attempt) = accepted {
            return Ok(LmiAttempt {
                solver: report,
                ..attempt
            });
        }
        let x = self.point_of_margin_iterate(&outcome.y, margin);
        if !report.claims_solution() || x.iter().any(|v| !v.is_finite()) {
            return Ok(LmiAttempt {
                certified: false,
                unknowns: None,
                observer: None,
                certificate: None,
                solver: report,
            });
        }
        self.check_point(self.unknowns_of(&x), report, rate, decay, margin)
    }

    /// The feasibility SDP at (λ, γ) with margin ε: −LMI(γ, λ) − ε I ⪰ 0, P1 − I ⪰ 0,
    /// P2 − I ⪰ 0, no objective.
    fn feasibility_problem(&self, rate: SamplingRate, decay: DecayRate, margin: f64) -> SdpProblem {
        let d = self.layout.n + self.layout.p;
        let mut problem = SdpProblem::new(self.layout.len());
        let neg_lmi = AffineSymMap::combination(&[
            (-1.0, &self.base),
            (-decay.get(), &self.gamma_part),
            (-rate.get(), &self.lambda_part),
        ])
        .with_constant(&(-DMatrix::identity(d, d) * margin));
        problem.add_psd(neg_lmi);
        problem.add_psd(self.p1_minus_identity.clone());
        problem.add_psd(self.p2_minus_identity.clone());
        problem
    }

    /// The check of a solver's point ([`Self::check_point`]), when it claims one.
    fn attempt_of(
        &self,
        solution: crate::sdp::SdpSolution,
        rate: SamplingRate,
        decay: DecayRate,
        margin: f64,
    ) -> Result<LmiAttempt> {
        if !solution.report.claims_solution() || solution.x.iter().any(|v| !v.is_finite()) {
            return Ok(LmiAttempt {
                certified: false,
                unknowns: None,
                observer: None,
                certificate: None,
                solver: solution.report,
            });
        }
        let unknowns = self.unknowns_of(&solution.x);
        self.check_point(unknowns, solution.report, rate, decay, margin)
    }

    /// LMI (23) as an optimization instead of a feasibility problem, the searches' retry when
    /// the feasibility solve fails near the boundary: maximize t subject to
    /// LMI(γ, λ) ⪯ −t I, P ⪰ I, trace P ≤ `trace_cap` (the cap bounds t, since the LMI is
    /// homogeneous). Always feasible, so the interior-point method does not stall on an
    /// almost-infeasible problem; the returned point is checked like any other, with `margin`.
    pub(crate) fn solve_max_margin(
        &self,
        rate: SamplingRate,
        decay: DecayRate,
        margin: f64,
        trace_cap: f64,
    ) -> Result<(LmiAttempt, Option<f64>)> {
        let (n, p) = (self.layout.n, self.layout.p);
        let d = n + p;
        let nv = self.layout.len() + 1;
        let t_var = nv - 1;
        let widen =
            |m: &AffineSymMap, extra: Option<DMatrix<f64>>| m.with_variables(nv, t_var, extra);
        let mut problem = SdpProblem::new(nv);
        let mut c = vec![0.0; nv];
        c[t_var] = -1.0;
        problem.set_objective(c);
        // −LMI(γ, λ) − t I ⪰ 0
        let neg_lmi = AffineSymMap::combination(&[
            (-1.0, &self.base),
            (-decay.get(), &self.gamma_part),
            (-rate.get(), &self.lambda_part),
        ]);
        problem.add_psd(widen(&neg_lmi, Some(-DMatrix::identity(d, d))));
        problem.add_psd(widen(&self.p1_minus_identity, None));
        problem.add_psd(widen(&self.p2_minus_identity, None));
        let mut trace = Vec::new();
        for j in 0..n {
            trace.push((upper_index(j, j), 1.0));
        }
        for j in 0..p {
            trace.push((self.layout.p2() + upper_index(j, j), 1.0));
        }
        problem.add_inequality(trace, trace_cap);
        let solution = problem.solve()?;
        let t = solution.x.get(t_var).copied().filter(|v| v.is_finite());
        if !solution.report.claims_solution() || solution.x.iter().any(|v| !v.is_finite()) {
            return Ok((
                LmiAttempt {
                    certified: false,
                    unknowns: None,
                    observer: None,
                    certificate: None,
                    solver: solution.report,
                },
                None,
            ));
        }
        let unknowns = self.unknowns_of(&solution.x[..nv - 1]);
        let attempt = self.check_point(unknowns, solution.report, rate, decay, margin)?;
        Ok((attempt, t))
    }

    /// The eigenvalue check of a point (P1, P2, Q̄, R̄) at (λ, γ), without solving: a point
    /// certified at (λ, γ') certifies every γ ≤ γ' and λ ≥ λ' (LMI (23) is monotone), which
    /// the curve uses to repair itself. A point whose eigenvalues cannot be computed is an
    /// error, never a pass.
    pub fn check_point(
        &self,
        unknowns: LmiUnknowns,
        solver: SolverReport,
        rate: SamplingRate,
        decay: DecayRate,
        margin: f64,
    ) -> Result<LmiAttempt> {
        let lmi = observer_lmi_matrix(&self.extended, &self.h2, &unknowns, rate, decay);
        let lmi_eigs = symmetric_eigenvalues(&lmi)?;
        let mut p_eigs = symmetric_eigenvalues(&unknowns.p1)?;
        p_eigs.extend(symmetric_eigenvalues(&unknowns.p2)?);
        let (Some(&lmi_max), Some(p_min), Some(p_max)) = (
            lmi_eigs.last(),
            p_eigs.iter().copied().reduce(f64::min),
            p_eigs.iter().copied().reduce(f64::max),
        ) else {
            return Err(CoreError::numerical(
                "LMI (23) certificate: the point has no eigenvalues",
            ));
        };
        let certificate = Certificate {
            lmi_max_eigenvalue: lmi_max,
            p_min_eigenvalue: p_min,
            p_max_eigenvalue: p_max,
            condition_number: (p_min > 0.0).then(|| p_max / p_min),
        };
        let observer = unknowns.observer(&self.h2);
        let certified = certificate.certifies(margin) && observer.is_some();
        Ok(LmiAttempt {
            certified,
            unknowns: Some(unknowns),
            observer,
            certificate: Some(certificate),
            solver,
        })
    }

    /// For p = 1 only: a lower bound on λ_min(γ) from one SDP (docs/math.md §6): min λ subject
    /// to LMI(γ, λ) ⪯ 0, P2 = 1 and P1 ⪰ 0. Every point the certified search accepts
    /// (P1 ⪰ I, P2 ⪰ I, LMI ⪯ −εI) divided by its scalar P2 is feasible here, so this optimum
    /// is at most λ_min; the solver's *dual* objective bounds the optimum from below whatever
    /// the primal accuracy, so it is the value returned (None when the solve is not
    /// trustworthy). The bound starts a bracket; it is never an answer. The solver's point
    /// (P2 = 1) comes with it when it claims one: the search poses its first probes in that
    /// point's coordinates ([`Self::in_coordinates_near`]).
    pub fn min_rate_lower_bound(
        &self,
        decay: DecayRate,
    ) -> Result<(Option<f64>, SolverReport, Option<LmiUnknowns>)> {
        let (n, p) = (self.layout.n, self.layout.p);
        debug_assert_eq!(p, 1);
        let d = n + p;
        let nv = self.layout.len() + 1;
        let lambda_var = nv - 1;
        let layout = self.layout;
        let (e, h) = (&self.extended, &self.h2);
        let mut problem = SdpProblem::new(nv);
        let mut c = vec![0.0; nv];
        c[lambda_var] = 1.0;
        problem.set_objective(c);
        problem.add_equality(vec![(layout.p2(), 1.0)], 1.0);
        // −LMI(γ, λ) ⪰ 0 with the λ P2 term written as λ·diag(0, 1) (P2 = 1).
        let mut reset = DMatrix::zeros(d, d);
        reset[(n, n)] = 1.0;
        let neg_lmi = AffineSymMap::from_linear(d, nv, &DMatrix::zeros(d, d), |x| {
            -(lmi_block(e, h, &layout.unpack(x), decay.get(), 0.0) - &reset * x[lambda_var])
        });
        problem.add_psd(neg_lmi);
        let p1 =
            AffineSymMap::from_linear(n, nv, &DMatrix::zeros(n, n), |x| sym_from_vars(x, 0, n));
        problem.add_psd(p1);
        let solution = problem.solve()?;
        let point = (solution.report.claims_solution() && solution.x.iter().all(|v| v.is_finite()))
            .then(|| layout.unpack(&solution.x[..nv - 1]));
        let report = solution.report;
        let dual = report.dual_objective;
        // A dual objective from a solve that did not converge bounds nothing; the solver's
        // tolerance (1e-8 relative) is given back so the bound stays below the optimum.
        let bound = (report.status == crate::sdp::SolverStatus::Solved && dual.is_finite())
            .then(|| dual - 1e-6 * dual.abs().max(1.0));
        Ok((bound, report, point))
    }
}

/// The eigenvalues of 𝔄 as (Re μ, how many eigenvalues have it), one entry per cluster of
/// computed eigenvalues (empty if they fail).
fn modes_of(extended: &DMatrix<f64>) -> Vec<(f64, usize)> {
    crate::linalg::eigenvalue_clusters(extended)
        .map(|clusters| {
            clusters
                .iter()
                .map(|c| {
                    // A complex cluster stands for a conjugate pair.
                    let pair = if c.im > 0.0 { 2 } else { 1 };
                    (c.re, pair * c.multiplicity)
                })
                .collect()
        })
        .unwrap_or_default()
}

/// (1/p) Σ (γ + 2 Re μ) over the modes with γ + 2 Re μ > 0, less 10⁻⁹ of itself for the
/// rounding of the clusters' means ([`ObserverLmi::mode_bound`] without the necessary
/// bound).
fn bound_from_modes(modes: &[(f64, usize)], p: usize, decay: DecayRate) -> f64 {
    let g = decay.get();
    let sum: f64 = modes
        .iter()
        .map(|&(re, count)| (g + 2.0 * re, count))
        .filter(|(t, _)| *t > 0.0)
        .map(|(t, count)| t * count as f64)
        .sum();
    let bound = sum / p.max(1) as f64;
    bound - 1e-9 * (1.0 + bound.abs())
}

/// The λ LMI (23) must exceed at γ ([`ObserverLmi::mode_bound`], docs/math.md §7: for
/// p = 1 its infimum), without assembling the LMI: what `check` reports.
pub fn lmi_rate_bound(design: &crate::design::Design, decay: DecayRate) -> f64 {
    bound_from_modes(&modes_of(&design.extended), design.h2.nrows(), decay)
        .max(necessary_rate(design.extended_abscissa, decay))
}

/// γ + 2 max Re eig 𝔄 clamped at 0, from the spectral abscissa of 𝔄 (docs/math.md §7).
fn necessary_rate(extended_abscissa: f64, decay: DecayRate) -> f64 {
    (decay.get() + 2.0 * extended_abscissa).max(0.0)
}

/// The work of one solve of LMI (23) of size d = n + p, in units of a solve of Example 1
/// (d = 9): (d/9)⁴, times (d/20)^2.7 beyond d = 20 (docs/scenario.md, limits). Measured
/// per interior-point iteration on this machine: 28× Example 1's at d = 20 (`two-output`,
/// (20/9)⁴ = 24), 110× at d = 25 (n = 24, p = 1, where (25/9)⁴ alone is 60 and let a curve
/// at the size limit run 97 s).
pub fn solve_weight(dimension: usize) -> f64 {
    let d = dimension as f64;
    ((d / 9.0).powi(4) * (d / 20.0).powf(2.7).max(1.0)).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn lmi_of(text: &str) -> (ObserverLmi, f64) {
        let (_, m) = Scenario::from_json(text).expect("preset");
        let design = crate::design::design(&m).expect("design");
        (ObserverLmi::new(&design), m.margin)
    }

    /// A deterministic, well-conditioned "random" matrix.
    fn matrix(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        DMatrix::from_fn(rows, cols, |i, j| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let r = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            r + if i == j { 2.0 } else { 0.0 }
        })
    }

    #[test]
    fn example1_lmi_certifies_at_a_feasible_iterate_in_fewer_iterations_than_converged() {
        use crate::sdp::Termination;
        let (lmi, margin) = lmi_of(include_str!("../../../assets/presets/example1.json"));
        let (rate, decay) = (SamplingRate(2.0), DecayRate(0.1));
        let early = lmi.solve(rate, decay, margin).expect("solves");
        let converged = lmi
            .feasibility_problem(rate, decay, margin)
            .solve()
            .expect("solves");
        let converged_iterations = converged.report.iterations;
        let converged = lmi
            .attempt_of(converged, rate, decay, margin)
            .expect("checks");
        assert!(early.certified && converged.certified);
        assert_eq!(early.solver.termination, Termination::Feasible);
        assert_eq!(converged.solver.termination, Termination::Converged);
        assert!(
            early.solver.iterations < converged_iterations,
            "{} vs {converged_iterations}",
            early.solver.iterations
        );
    }

    #[test]
    fn a_point_posed_in_other_coordinates_maps_back_by_the_congruence_of_lmi_23() {
        let (lmi, _) = lmi_of(include_str!("../../../assets/presets/two-output.json"));
        let (n, p) = (lmi.layout.n, lmi.layout.p);
        let (t1, t2) = (matrix(n, n, 1), matrix(p, p, 2));
        let posed = lmi
            .in_coordinates(t1.clone(), t2.clone())
            .expect("invertible");
        let x: Vec<f64> = matrix(lmi.layout.len(), 1, 3).iter().copied().collect();
        let (rate, decay) = (SamplingRate(1.7), DecayRate(0.1));
        let posed_lmi = observer_lmi_matrix(
            &(&t1 * &lmi.extended * t1.clone().try_inverse().expect("inverse")),
            &(&t2 * &lmi.h2 * t1.clone().try_inverse().expect("inverse")),
            &posed.layout.unpack(&x),
            rate,
            decay,
        );
        let design_lmi =
            observer_lmi_matrix(&lmi.extended, &lmi.h2, &posed.unknowns_of(&x), rate, decay);
        let t = crate::linalg::block_diag(&[&t1, &t2]);
        let congruent = t.transpose() * posed_lmi * &t;
        let err = (&design_lmi - &congruent).abs().max();
        assert!(
            err <= 1e-9 * design_lmi.abs().max(),
            "LMI(mapped point) − Tᵀ LMI'(point) T = {err:e}"
        );
    }

    /// The dense method's probes and clarabel agree wherever the verdict is clear (γ = 0.1:
    /// necessary bound 1.70, λ_min ≈ 1.91), and below the necessary bound the probe proves
    /// infeasibility; a certified probe is a point checked in the design's coordinates.
    #[test]
    fn example1_probes_and_clarabel_agree_away_from_the_boundary() {
        let (lmi, margin) = lmi_of(include_str!("../../../assets/presets/example1.json"));
        let decay = DecayRate(0.1);
        for (rate, feasible) in [
            (1.2, false),
            (1.6, false),
            (1.8, false),
            (2.0, true),
            (3.0, true),
            (8.0, true),
        ] {
            let probe = lmi
                .probe(SamplingRate(rate), decay, margin)
                .expect("probes");
            let solve = lmi
                .solve(SamplingRate(rate), decay, margin)
                .expect("solves");
            assert_eq!(probe.solver.solver, IPM_NAME);
            assert_eq!(solve.solver.solver, crate::sdp::SOLVER_NAME);
            assert_eq!(
                probe.certified, feasible,
                "λ = {rate}: {:?}",
                probe.solver.status
            );
            assert_eq!(
                solve.certified, feasible,
                "λ = {rate}: {:?}",
                solve.solver.status
            );
            if feasible {
                let c = probe.certificate.expect("a certificate");
                assert!(c.certifies(margin), "{c:?}");
            } else if rate < lmi.necessary_sampling_rate(decay) {
                assert_eq!(
                    probe.solver.status,
                    SolverStatus::PrimalInfeasible,
                    "λ = {rate}"
                );
            }
        }
    }

    /// The single SDP's optimum has P1 ⪰ 0 singular, or slightly indefinite at reduced
    /// accuracy: its coordinates exist all the same (shifted to λ_min = 1e-9·λ_max), and in
    /// them Example 1 certifies just above the dual bound, where its own coordinates do not.
    #[test]
    fn example1_certifies_just_above_the_dual_bound_in_the_single_sdps_coordinates() {
        let (lmi, margin) = lmi_of(include_str!("../../../assets/presets/example1.json"));
        let decay = DecayRate(0.1);
        let (bound, report, point) = lmi.min_rate_lower_bound(decay).expect("solves");
        let (bound, point) = (bound.expect("a dual bound"), point.expect("a point"));
        assert!(report.claims_solution());
        let above = SamplingRate(bound / (1.0 - 1e-3));
        let posed = lmi.in_coordinates_near(&point).expect("coordinates");
        let framed = posed.solve(above, decay, margin).expect("solves");
        assert!(framed.certified, "{:?}", framed.solver.status);
        let own = lmi.solve(above, decay, margin).expect("solves");
        assert!(!own.certified, "{:?}", own.certificate);
        // A P1 with an eigenvalue of −1e-7 (as `AlmostSolved` returns) still gives coordinates.
        let e = symmetric_eigenvalues(&point.p1).expect("eigenvalues");
        let indefinite = LmiUnknowns {
            p1: &point.p1 - DMatrix::identity(8, 8) * (e[0] + 1e-7),
            ..point.clone()
        };
        assert!(lmi.in_coordinates_of(&indefinite).is_none());
        let shifted = lmi.in_coordinates_near(&indefinite).expect("coordinates");
        let framed = shifted.solve(above, decay, margin).expect("solves");
        assert!(framed.certified, "{:?}", framed.solver.status);
        // Far from P ⪰ 0 it is not a boundary point: no coordinates.
        let far = LmiUnknowns {
            p1: &point.p1 - DMatrix::identity(8, 8) * (e[0] + 1e-3 * e[7]),
            ..point.clone()
        };
        assert!(lmi.in_coordinates_near(&far).is_none());
    }

    #[test]
    fn posed_in_a_certified_points_coordinates_two_output_certifies_where_its_own_stall() {
        let (lmi, margin) = lmi_of(include_str!("../../../assets/presets/two-output.json"));
        let decay = DecayRate(0.1);
        let above = lmi.solve(SamplingRate(1.5), decay, margin).expect("solves");
        assert!(above.certified, "{:?}", above.solver.status);
        let posed = lmi
            .in_coordinates_of(above.unknowns.as_ref().expect("point"))
            .expect("a frame");
        let near = SamplingRate(1.41);
        let own = lmi.solve(near, decay, margin).expect("solves");
        let framed = posed.solve(near, decay, margin).expect("solves");
        assert!(!own.certified, "the design's coordinates stall here");
        assert!(framed.certified, "{:?}", framed.solver.status);
        // The check ran in the design's coordinates: P ⪰ I and the margin hold there.
        let c = framed.certificate.expect("checked");
        assert!(c.p_min_eigenvalue >= P_MIN_ACCEPTED && c.lmi_max_eigenvalue <= -0.5 * margin);
    }

    /// Natively the n + p = 20 LMI is factored by faer, on wasm32 by QDLDL (ARCHITECTURE.md,
    /// "Determinism across targets"): both certify the preset's (λ, γ), and their observers
    /// agree to the solver's accuracy: the feasibility SDP's point is not unique, and clarabel
    /// stops within its tolerances of it (measured natively: Q 1.6e-5, W 2.0e-5 relative).
    #[test]
    fn two_output_point_is_the_same_with_either_kkt_factorization() {
        use crate::sdp::{KktFactorization, KktSolver};
        let (lmi, margin) = lmi_of(include_str!("../../../assets/presets/two-output.json"));
        let (rate, decay) = (SamplingRate(6.0), DecayRate(0.05));
        let solve = |kkt_solver| {
            let options = SolverOptions {
                kkt_solver,
                dense_ipm: false,
                ..Default::default()
            };
            lmi.solve_with(rate, decay, margin, &options)
                .expect("solves")
        };
        let (auto, qdldl) = (solve(KktSolver::Auto), solve(KktSolver::Qdldl));
        assert!(auto.certified && qdldl.certified);
        let expected = if cfg!(target_arch = "wasm32") {
            KktFactorization::Qdldl
        } else {
            KktFactorization::Faer
        };
        assert_eq!(auto.solver.linear_solver, Some(expected));
        assert_eq!(qdldl.solver.linear_solver, Some(KktFactorization::Qdldl));
        let (q_a, w_a) = auto.observer.expect("observer");
        let (q_q, w_q) = qdldl.observer.expect("observer");
        let relative = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() / b.amax();
        let (dq, dw) = (relative(&q_a, &q_q), relative(&w_a, &w_q));
        eprintln!(
            "faer vs QDLDL: Q {dq:.2e}, W {dw:.2e}; iterations {} vs {}",
            auto.solver.iterations, qdldl.solver.iterations
        );
        assert!(dq <= 1e-4 && dw <= 1e-4, "Q differs by {dq:e}, W by {dw:e}");
    }

    /// Every p = 1 preset's LMI is factored by QDLDL on every target, the feasibility SDP and
    /// the searches' max-margin form alike, hence the same bits natively and in wasm32 (the
    /// golden test of `tests/solver_on_every_target.rs` checks Example 1's).
    #[test]
    fn every_p1_presets_lmi_is_factored_by_qdldl_on_every_target() {
        use crate::sdp::KktFactorization;
        for text in [
            include_str!("../../../assets/presets/example1.json"),
            include_str!("../../../assets/presets/example1-published.json"),
            include_str!("../../../assets/presets/example2.json"),
            include_str!("../../../assets/presets/example2-published.json"),
            include_str!("../../../assets/presets/ramp-double-integrator.json"),
        ] {
            let (lmi, margin) = lmi_of(text);
            let (rate, decay) = (SamplingRate(4.0), DecayRate(0.05));
            let feasibility = lmi.solve(rate, decay, margin).expect("solves");
            let (max_margin, _) = lmi
                .solve_max_margin(rate, decay, margin, 1e4)
                .expect("solves");
            for report in [feasibility.solver, max_margin.solver] {
                assert_eq!(
                    report.linear_solver,
                    Some(KktFactorization::Qdldl),
                    "{text:.60}"
                );
            }
        }
    }

    /// The reduction behind [`ObserverLmi::mode_bound`] (docs/math.md §7): on the kernel of
    /// [H2, I], LMI (23) is He(P̃ 𝔄_γ) − λ H2ᵀ P2 H2 with P̃ = P1 + H2ᵀ P2 H2, whatever Q̄ and R̄
    /// are, so they can be eliminated.
    #[test]
    fn lmi23_on_the_kernel_of_h2_i_is_free_of_q_r() {
        let (n, p) = (6, 2);
        let extended = matrix(n, n, 1);
        let h2 = matrix(p, n, 2);
        let spd = |k: usize, seed: u64| {
            let a = matrix(k, k, seed);
            &a * a.transpose() + DMatrix::identity(k, k)
        };
        let (gamma, lambda) = (0.3, 1.7);
        let mut kernel = DMatrix::zeros(n + p, n);
        kernel
            .view_mut((0, 0), (n, n))
            .copy_from(&DMatrix::identity(n, n));
        kernel.view_mut((n, 0), (p, n)).copy_from(&(-&h2));
        let (p1, p2) = (spd(n, 3), spd(p, 4));
        let s = h2.transpose() * &p2 * &h2;
        let p_tilde = &p1 + &s;
        let reduced =
            &p_tilde * &extended + extended.transpose() * &p_tilde + &p_tilde * gamma - &s * lambda;
        for seed in [5u64, 6] {
            let u = LmiUnknowns {
                p1: p1.clone(),
                p2: p2.clone(),
                q_bar: matrix(n, p, seed) * 10.0,
                r_bar: matrix(p, p, seed + 10) * 10.0,
            };
            let projected =
                kernel.transpose() * lmi_block(&extended, &h2, &u, gamma, lambda) * &kernel;
            let scale = reduced.abs().max();
            assert!(
                (&projected - &reduced).abs().max() <= 1e-12 * scale,
                "seed {seed}"
            );
        }
    }

    /// The bound from all the modes lies below every single SDP's optimum (p = 1, P2 = 1, no
    /// margin) on the p = 1 presets, and on Example 1 it is Σ (γ + 2 Re μ) over the modes
    /// 0.8, ±i: 1.6 + 3γ, which that SDP approaches to 4.1·10⁻⁴ (clarabel).
    #[test]
    fn mode_bound_lies_below_the_single_sdps_optimum_and_is_1_6_plus_3_gamma_on_example1() {
        for (text, example1) in [
            (include_str!("../../../assets/presets/example1.json"), true),
            (include_str!("../../../assets/presets/example2.json"), false),
            (
                include_str!("../../../assets/presets/ramp-double-integrator.json"),
                false,
            ),
        ] {
            let (lmi, _) = lmi_of(text);
            for gamma in [0.0, 0.02, 0.07, 0.3] {
                let decay = DecayRate(gamma);
                let bound = lmi.mode_bound(decay);
                assert!(bound >= lmi.necessary_sampling_rate(decay));
                let (_, report, _) = lmi.min_rate_lower_bound(decay).expect("solves");
                let star = report.objective.expect("an optimum");
                assert!(star >= bound, "{text:.40} γ = {gamma}: {star} < {bound}");
                if example1 {
                    let want = 1.6 + 3.0 * gamma;
                    assert!((bound - want).abs() <= 1e-8 * want, "{bound} vs {want}");
                    assert!(star - bound <= 5e-4 * bound, "{star} vs {bound}");
                }
            }
        }
    }
}
