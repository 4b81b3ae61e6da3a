//! A small semidefinite-programming layer over clarabel: affine symmetric-matrix expressions
//! in a vector of decision variables, `G(x) ⪰ 0` blocks, linear objective, and a solve that
//! reports clarabel's status, iterations, residuals and time without interpreting them.
//!
//! Clarabel's form is `min cᵀx  s.t.  A x + s = b, s ∈ K`. A block `G(x) = G₀ + Σ x_v G_v ⪰ 0`
//! becomes rows of the PSD-triangle cone: `s = svec(G(x))`, so `A = −[svec G_v]` and
//! `b = svec G₀`, where `svec` stacks the upper triangle column by column with the
//! off-diagonal entries scaled by √2 (clarabel's `PSDTriangleConeT` convention).
//!
//! Whether a returned point is any good is not decided here: callers check it (see
//! `lmi.rs`), because near the edge of feasibility the solver reports success on points that
//! do not certify anything.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus as ClarabelStatus, SupportedConeT,
};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::error::CoreError;
use crate::linalg::{triangle_len, upper_index};

/// Name and version of the solver, reported with every result that used it.
pub const SOLVER_NAME: &str = "clarabel";
/// The clarabel version this crate is built against (checked by a test against Cargo.lock).
pub const SOLVER_VERSION: &str = "0.11.1";

/// An affine map x ↦ G(x) = G₀ + Σ_v x_v G_v into symmetric d × d matrices, stored by the
/// sparse svec columns of each G_v.
#[derive(Clone, Debug)]
pub struct AffineSymMap {
    dim: usize,
    constant: Vec<f64>,
    /// `columns[v]` = non-zero (svec row, value) of svec(G_v).
    columns: Vec<Vec<(usize, f64)>>,
}

/// svec of a symmetric matrix (reads the upper triangle).
fn svec(m: &DMatrix<f64>) -> Vec<f64> {
    let d = m.nrows();
    let mut out = vec![0.0; triangle_len(d)];
    for j in 0..d {
        for i in 0..=j {
            let scale = if i == j {
                1.0
            } else {
                std::f64::consts::SQRT_2
            };
            out[upper_index(i, j)] = scale * m[(i, j)];
        }
    }
    out
}

impl AffineSymMap {
    /// Builds the map from its linear part, given as a function evaluated at the unit vectors
    /// (the function must be linear: `linear(0) = 0`), and a constant matrix.
    ///
    /// Evaluating at unit vectors keeps a single definition of each matrix inequality: the
    /// same function that builds the solver's rows evaluates the returned point for the check.
    pub fn from_linear(
        dim: usize,
        n_vars: usize,
        constant: &DMatrix<f64>,
        linear: impl Fn(&[f64]) -> DMatrix<f64>,
    ) -> Self {
        let mut e = vec![0.0; n_vars];
        let columns = (0..n_vars)
            .map(|v| {
                e[v] = 1.0;
                let g = linear(&e);
                e[v] = 0.0;
                sparse(&svec(&g))
            })
            .collect();
        Self {
            dim,
            constant: svec(constant),
            columns,
        }
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The same linear part with constant `c` (replacing the current one).
    pub fn with_constant(mut self, c: &DMatrix<f64>) -> Self {
        self.constant = svec(c);
        self
    }

    pub fn n_vars(&self) -> usize {
        self.columns.len()
    }

    /// Σ_k w_k · map_k, all maps of the same shape: reuses the evaluated columns when a
    /// parameter (γ, λ) multiplies one part of an inequality.
    pub fn combination(terms: &[(f64, &AffineSymMap)]) -> Self {
        let Some((_, first)) = terms.first() else {
            return Self {
                dim: 0,
                constant: Vec::new(),
                columns: Vec::new(),
            };
        };
        let (dim, n_vars, len) = (first.dim, first.n_vars(), first.constant.len());
        let mut constant = vec![0.0; len];
        let mut dense = vec![0.0; len];
        let mut columns = Vec::with_capacity(n_vars);
        for v in 0..n_vars {
            dense.iter_mut().for_each(|x| *x = 0.0);
            for (w, map) in terms {
                for &(r, val) in &map.columns[v] {
                    dense[r] += w * val;
                }
            }
            columns.push(sparse(&dense));
        }
        for (w, map) in terms {
            for (c, m) in constant.iter_mut().zip(&map.constant) {
                *c += w * m;
            }
        }
        Self {
            dim,
            constant,
            columns,
        }
    }

    /// The same map over `n_vars` variables (the old ones first), plus `extra` times the
    /// variable `var` when given: how a problem gains a variable such as a margin t.
    pub fn with_variables(&self, n_vars: usize, var: usize, extra: Option<DMatrix<f64>>) -> Self {
        let mut columns = self.columns.clone();
        columns.resize(n_vars, Vec::new());
        if let Some(m) = extra {
            columns[var] = sparse(&svec(&m));
        }
        Self {
            dim: self.dim,
            constant: self.constant.clone(),
            columns,
        }
    }

    /// G_v as a dense symmetric matrix (column-major), None when G_v = 0.
    pub(crate) fn dense_column(&self, v: usize) -> Option<Vec<f64>> {
        let col = self.columns.get(v).filter(|c| !c.is_empty())?;
        Some(dense_of_svec(self.dim, col.iter().copied()))
    }

    /// G(x) as a dense symmetric matrix.
    pub fn evaluate(&self, x: &[f64]) -> DMatrix<f64> {
        let mut s = self.constant.clone();
        for (col, &xv) in self.columns.iter().zip(x) {
            for &(r, val) in col {
                s[r] += xv * val;
            }
        }
        let d = self.dim;
        DMatrix::from_fn(d, d, |i, j| {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            let scale = if a == b {
                1.0
            } else {
                std::f64::consts::FRAC_1_SQRT_2
            };
            scale * s[upper_index(a, b)]
        })
    }
}

/// The dense symmetric d × d matrix (column-major) of svec entries (row, value).
fn dense_of_svec(d: usize, entries: impl Iterator<Item = (usize, f64)>) -> Vec<f64> {
    let mut position = Vec::with_capacity(triangle_len(d));
    for j in 0..d {
        for i in 0..=j {
            debug_assert_eq!(upper_index(i, j), position.len());
            position.push((i, j));
        }
    }
    let mut m = vec![0.0; d * d];
    for (r, val) in entries {
        let (i, j) = position[r];
        let v = if i == j {
            val
        } else {
            val * std::f64::consts::FRAC_1_SQRT_2
        };
        m[i + j * d] = v;
        m[j + i * d] = v;
    }
    m
}

fn sparse(dense: &[f64]) -> Vec<(usize, f64)> {
    dense
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(r, v)| (r, *v))
        .collect()
}

/// The clarabel settings this crate exposes (the rest stay at clarabel's defaults), and
/// whether LMI (23)'s feasibility solves may go to the dense interior-point method instead.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SolverOptions {
    /// LMI (23)'s feasibility solves of size n + p ≤ [`crate::lmi::IPM_MAX_DIMENSION`] by
    /// `ipm.rs` (the default); off, and for every other problem, clarabel.
    pub dense_ipm: bool,
    pub chordal_decomposition: bool,
    pub presolve: bool,
    pub iterative_refinement: bool,
    pub equilibrate: bool,
    pub max_iter: u32,
    pub kkt_solver: KktSolver,
    pub termination: Termination,
}

/// How clarabel factors its KKT systems.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum KktSolver {
    /// clarabel's "auto" rule: from the AMD ordering's flop count per factor non-zero (≥ 40:
    /// supernodal faer, else QDLDL). wasm32 is built without faer, where "auto" is QDLDL; so
    /// small LMIs (Example 1) factor identically on every target, and larger ones
    /// (`two-output`, n + p = 20) natively with faer, about twice as fast, to the same
    /// certification: every point is checked by eigenvalues, whichever factorization found it.
    Auto,
    /// QDLDL always: what wasm32 runs (the tests compare the two natively).
    #[cfg_attr(not(test), allow(dead_code))]
    Qdldl,
}

impl KktSolver {
    fn clarabel_name(self) -> &'static str {
        match self {
            KktSolver::Auto => "auto",
            KktSolver::Qdldl => "qdldl",
        }
    }
}

impl Default for SolverOptions {
    /// clarabel's defaults but for iterative refinement, which is off: every point is checked
    /// by eigenvalues afterwards, and the refinement's extra KKT solves cost a quarter of a
    /// solve (Example 1: 6.7 → 4.9 ms at the same 16 iterations). In the searches, which pose
    /// the LMI in a certified point's coordinates, it bought no verdict (6-point curves of
    /// four presets: 381 → 369 solves, 11.2 → 9.0 s CPU). In the design's own coordinates
    /// near the boundary it can (`two-output`, γ = 0.1, λ = 1.43 certifies only with it):
    /// the searches' last retry turns it back on, and `synth` approaches such a λ from above.
    fn default() -> Self {
        Self {
            dense_ipm: true,
            chordal_decomposition: true,
            presolve: true,
            iterative_refinement: false,
            equilibrate: true,
            max_iter: 200,
            kkt_solver: KktSolver::Auto,
            termination: Termination::Converged,
        }
    }
}

/// A linear row `aᵀx` with a right-hand side.
#[derive(Clone, Debug)]
struct LinearRow {
    coeffs: Vec<(usize, f64)>,
    rhs: f64,
}

/// min cᵀx subject to equalities `aᵀx = r`, inequalities `aᵀx ≤ r`, and PSD blocks `G(x) ⪰ 0`.
#[derive(Clone, Debug, Default)]
pub struct SdpProblem {
    n_vars: usize,
    objective: Vec<f64>,
    equalities: Vec<LinearRow>,
    inequalities: Vec<LinearRow>,
    blocks: Vec<AffineSymMap>,
}

/// clarabel's termination status, one to one (serialized by name, e.g. `"Solved"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SolverStatus {
    Unsolved,
    Solved,
    PrimalInfeasible,
    DualInfeasible,
    AlmostSolved,
    AlmostPrimalInfeasible,
    AlmostDualInfeasible,
    MaxIterations,
    MaxTime,
    NumericalError,
    InsufficientProgress,
    CallbackTerminated,
}

impl From<ClarabelStatus> for SolverStatus {
    fn from(s: ClarabelStatus) -> Self {
        match s {
            ClarabelStatus::Unsolved => SolverStatus::Unsolved,
            ClarabelStatus::Solved => SolverStatus::Solved,
            ClarabelStatus::PrimalInfeasible => SolverStatus::PrimalInfeasible,
            ClarabelStatus::DualInfeasible => SolverStatus::DualInfeasible,
            ClarabelStatus::AlmostSolved => SolverStatus::AlmostSolved,
            ClarabelStatus::AlmostPrimalInfeasible => SolverStatus::AlmostPrimalInfeasible,
            ClarabelStatus::AlmostDualInfeasible => SolverStatus::AlmostDualInfeasible,
            ClarabelStatus::MaxIterations => SolverStatus::MaxIterations,
            ClarabelStatus::MaxTime => SolverStatus::MaxTime,
            ClarabelStatus::NumericalError => SolverStatus::NumericalError,
            ClarabelStatus::InsufficientProgress => SolverStatus::InsufficientProgress,
            ClarabelStatus::CallbackTerminated => SolverStatus::CallbackTerminated,
        }
    }
}

impl SolverStatus {
    /// The solver claims a solution (at full or reduced accuracy). Not a certificate.
    pub fn claims_solution(self) -> bool {
        matches!(self, SolverStatus::Solved | SolverStatus::AlmostSolved)
    }

    /// The solver claims a certificate of primal infeasibility.
    pub fn claims_infeasible(self) -> bool {
        matches!(
            self,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
        )
    }
}

impl std::fmt::Display for SolverStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self, f)
    }
}

/// What clarabel returned, verbatim.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SolverReport {
    pub solver: String,
    pub solver_version: String,
    /// clarabel's termination status.
    pub status: SolverStatus,
    pub iterations: u32,
    /// Residuals and objective at the returned point; absent when clarabel has none (NaN,
    /// e.g. after a certificate of infeasibility).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub primal_residual: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dual_residual: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<f64>,
    /// The dual objective: a lower bound on a minimization's optimum when the dual is
    /// (nearly) feasible. Not serialized: only the searches use it.
    #[serde(skip)]
    pub dual_objective: f64,
    /// clarabel's own timer (seconds).
    pub solve_time: f64,
    /// The sparse LDL that factored the KKT systems; absent when nothing was solved.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_solver: Option<KktFactorization>,
    /// Which stopping rule ended the solve whose point this is ([`Termination`]); the
    /// iterations and time above include a first stage whose point did not serve.
    #[serde(default)]
    pub termination: Termination,
}

/// When clarabel stops.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Termination {
    /// clarabel's own tolerances (10⁻⁸ on the residuals and on the duality gap).
    #[default]
    Converged,
    /// A feasibility problem's first stage ([`SdpProblem::solve_feasibility`]): stopped at
    /// the first iterate with primal and dual residuals below [`FEASIBLE_TOLERANCE`] and
    /// κ/τ ≤ 1, whatever the gap (clarabel then reports `CallbackTerminated`).
    Feasible,
}

/// The residual tolerance (clarabel's relative residuals) of a feasibility solve's first
/// stage, which also asks κ/τ ≤ 1 (the homogeneous embedding's ratio, which clarabel's own
/// "solved" asks too). Measured on LMI (23) (`two-output` at (6, 0.05), and at γ = 0.1,
/// λ = 1.45 and 1.47 posed in a certified point's coordinates): the first iterate with both
/// residuals below 10⁻⁶ certified in each (iteration 8, 7, 6 of the converged 12, 9, 8),
/// the last uncertified ones before it had a dual residual of 10⁻⁵. The κ/τ test keeps the
/// first stage from stopping where the iterate only looks feasible: in the design's
/// coordinates near λ_min, κ/τ grows to 10⁵–10⁸ while the relative residuals fall below
/// 10⁻⁶ (Example 1's curve: without it 58 of 86 early stops did not certify, most of them
/// before a certificate of infeasibility two iterations on; with it every early stop did).
pub const FEASIBLE_TOLERANCE: f64 = 1e-6;

/// The LDL factorization clarabel used for its KKT systems (`SolverOptions::kkt_solver` chooses).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KktFactorization {
    /// QDLDL: every target, and for small systems natively too.
    Qdldl,
    /// faer's supernodal LDL: natively only, when clarabel's rule finds the factor dense.
    Faer,
}

impl KktFactorization {
    /// From clarabel's name of its linear solver (None for one this build cannot have).
    fn from_clarabel(name: &str) -> Option<Self> {
        match name {
            "qdldl" => Some(Self::Qdldl),
            "faer" => Some(Self::Faer),
            _ => None,
        }
    }
}

impl std::fmt::Display for KktFactorization {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Qdldl => "QDLDL",
            Self::Faer => "faer",
        })
    }
}

impl SolverReport {
    /// The solver claims a solution (at full or reduced accuracy), or a feasibility solve's
    /// first stage stopped it at a feasible iterate ([`Termination::Feasible`]). Not a
    /// certificate.
    pub fn claims_solution(&self) -> bool {
        self.status.claims_solution() || self.stopped_at_feasible_iterate()
    }

    /// A feasibility solve's first stage stopped clarabel (its termination callback).
    pub fn stopped_at_feasible_iterate(&self) -> bool {
        self.termination == Termination::Feasible && self.status == SolverStatus::CallbackTerminated
    }

    /// The solver claims a certificate of primal infeasibility.
    pub fn claims_infeasible(&self) -> bool {
        self.status.claims_infeasible()
    }

    /// How the solve ended, in words: clarabel's status, or the feasibility stage's stop.
    pub fn ending(&self) -> String {
        if self.stopped_at_feasible_iterate() {
            "stopped at a feasible iterate".to_string()
        } else {
            self.status.to_string()
        }
    }
}

/// A returned point with the solver's report.
#[derive(Clone, Debug)]
pub struct SdpSolution {
    pub x: Vec<f64>,
    pub report: SolverReport,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl SdpProblem {
    pub fn new(n_vars: usize) -> Self {
        Self {
            n_vars,
            objective: vec![0.0; n_vars],
            ..Self::default()
        }
    }

    pub fn n_vars(&self) -> usize {
        self.n_vars
    }

    pub fn set_objective(&mut self, c: Vec<f64>) {
        debug_assert_eq!(c.len(), self.n_vars);
        self.objective = c;
    }

    /// aᵀx = rhs.
    pub fn add_equality(&mut self, coeffs: Vec<(usize, f64)>, rhs: f64) {
        self.equalities.push(LinearRow { coeffs, rhs });
    }

    /// aᵀx ≤ rhs.
    pub fn add_inequality(&mut self, coeffs: Vec<(usize, f64)>, rhs: f64) {
        self.inequalities.push(LinearRow { coeffs, rhs });
    }

    /// G(x) ⪰ 0.
    pub fn add_psd(&mut self, block: AffineSymMap) {
        debug_assert_eq!(block.n_vars(), self.n_vars);
        self.blocks.push(block);
    }

    /// Solves with clarabel's default tolerances (1e-8), silently.
    pub fn solve(&self) -> Result<SdpSolution, CoreError> {
        self.solve_with(&SolverOptions::default())
    }

    /// A feasibility problem (no objective) solved in two stages: first stopped at the first
    /// iterate whose primal and dual residuals are below [`FEASIBLE_TOLERANCE`] with κ/τ ≤ 1
    /// ([`Termination::Feasible`]), and only when `judge` does not accept that point, the
    /// solve that `options` asks for, from the start. `judge` turns a solution into the
    /// caller's result and says whether it serves (for LMI (23): whether the point certifies).
    ///
    /// Why this holds up: the first stage is the converged solve itself, stopped early by a
    /// termination callback, so any status clarabel reaches before that (a certificate of
    /// infeasibility, a stall, a numerical failure) is the one the converged solve gives, and
    /// final. Without an objective there is no gap worth closing (c = 0: clarabel's gap, and
    /// the κ/τ ratio its "solved" also asks ≤ 1, only say how far the dual iterate is from
    /// zero), which costs the converged solve about a third of its iterations on LMI (23),
    /// with residuals already at 10⁻⁸–10⁻¹⁰. A point stopped early that `judge` rejects gets
    /// the second stage, whose report counts both stages' iterations and time.
    pub(crate) fn solve_feasibility<T>(
        &self,
        options: &SolverOptions,
        mut judge: impl FnMut(SdpSolution) -> Result<(T, bool), CoreError>,
    ) -> Result<T, CoreError> {
        debug_assert!(self.objective.iter().all(|c| *c == 0.0));
        let early = self.solve_with(&SolverOptions {
            termination: Termination::Feasible,
            ..options.clone()
        })?;
        let (iterations, time) = (early.report.iterations, early.report.solve_time);
        let stopped_early = early.report.stopped_at_feasible_iterate();
        let (value, accepted) = judge(early)?;
        if accepted || !stopped_early {
            return Ok(value);
        }
        let mut converged = self.solve_with(&SolverOptions {
            termination: Termination::Converged,
            ..options.clone()
        })?;
        converged.report.iterations += iterations;
        converged.report.solve_time += time;
        Ok(judge(converged)?.0)
    }

    /// One clarabel solve with the given solver options.
    pub(crate) fn solve_with(&self, options: &SolverOptions) -> Result<SdpSolution, CoreError> {
        let n = self.n_vars;
        // Rows in cone order: zero cone, nonnegative cone, then one PSD triangle per block.
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let push_rows =
            |rows: &[LinearRow], b: &mut Vec<f64>, cols: &mut Vec<Vec<(usize, f64)>>| {
                for row in rows {
                    let r = b.len();
                    for &(v, a) in &row.coeffs {
                        cols[v].push((r, a));
                    }
                    b.push(row.rhs);
                }
            };
        if !self.equalities.is_empty() {
            push_rows(&self.equalities, &mut b, &mut cols);
            cones.push(SupportedConeT::ZeroConeT(self.equalities.len()));
        }
        if !self.inequalities.is_empty() {
            push_rows(&self.inequalities, &mut b, &mut cols);
            cones.push(SupportedConeT::NonnegativeConeT(self.inequalities.len()));
        }
        for block in &self.blocks {
            let offset = b.len();
            for (v, col) in block.columns.iter().enumerate() {
                for &(r, val) in col {
                    cols[v].push((offset + r, -val));
                }
            }
            b.extend_from_slice(&block.constant);
            cones.push(SupportedConeT::PSDTriangleConeT(block.dim));
        }
        let m = b.len();
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for mut col in cols {
            col.sort_by_key(|&(r, _)| r);
            // Merge duplicates (an equality and a block never share a row, but be safe).
            let mut last: Option<usize> = None;
            for (r, v) in col {
                if last == Some(r) {
                    if let Some(z) = nzval.last_mut() {
                        *z += v;
                    }
                } else {
                    rowval.push(r);
                    nzval.push(v);
                    last = Some(r);
                }
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, n, colptr, rowval, nzval);
        let p = CscMatrix::zeros((n, n));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .chordal_decomposition_enable(options.chordal_decomposition)
            .presolve_enable(options.presolve)
            .iterative_refinement_enable(options.iterative_refinement)
            .equilibrate_enable(options.equilibrate)
            .max_iter(options.max_iter)
            // One thread per solve: the searches and curves run their own threads, and a
            // sequential factorization gives the same bits however many cores there are.
            .max_threads(1)
            .direct_solve_method(options.kkt_solver.clarabel_name().into())
            .build()
            .map_err(|e| CoreError::Solver(format!("settings: {e}")))?;
        let mut solver = DefaultSolver::new(&p, &self.objective, &a, &b, &cones, settings)
            .map_err(|e| CoreError::Solver(format!("problem setup: {e:?}")))?;
        if options.termination == Termination::Feasible {
            // Checked before clarabel's own tests at every iterate (its `solve` loop): a
            // point clarabel would stop at anyway is the same point either way.
            solver.set_termination_callback(|info: &clarabel::solver::DefaultInfo<f64>| {
                info.res_primal < FEASIBLE_TOLERANCE
                    && info.res_dual < FEASIBLE_TOLERANCE
                    && info.ktratio <= 1.0
            });
        }
        // clarabel asserts on some internal failures; natively such a panic becomes an error
        // (on wasm32 panics abort, which the app's runner reports as a dead worker).
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| solver.solve()))
            .map_err(|_| CoreError::Solver("clarabel panicked inside its iteration".into()))?;
        let sol = &solver.solution;
        let report = SolverReport {
            solver: SOLVER_NAME.to_string(),
            solver_version: SOLVER_VERSION.to_string(),
            status: sol.status.into(),
            iterations: sol.iterations,
            primal_residual: finite(sol.r_prim),
            dual_residual: finite(sol.r_dual),
            objective: finite(sol.obj_val),
            dual_objective: sol.obj_val_dual,
            solve_time: sol.solve_time,
            linear_solver: KktFactorization::from_clarabel(&solver.info.linsolver.name),
            termination: options.termination,
        };
        Ok(SdpSolution {
            x: sol.x.clone(),
            report,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reported_solver_version_is_the_one_in_cargo_lock() {
        let lock = include_str!("../../../Cargo.lock");
        let entry = lock
            .split("[[package]]")
            .find(|p| p.contains("name = \"clarabel\""))
            .expect("clarabel in lock");
        assert!(
            entry.contains(&format!("version = \"{SOLVER_VERSION}\"")),
            "{entry}"
        );
    }

    #[test]
    fn svec_round_trips_through_evaluate() {
        let m = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 5.0, 6.0, 3.0, 6.0, 9.0]);
        let map = AffineSymMap::from_linear(3, 1, &m, |x| DMatrix::identity(3, 3) * x[0]);
        let at = map.evaluate(&[2.0]);
        assert!((at - (m + DMatrix::identity(3, 3) * 2.0)).amax() < 1e-15);
    }

    /// x ⪰ 1 as [[x, 1], [1, x]] ⪰ 0 and x ≤ 3: a feasibility problem (no objective).
    fn interval_feasibility() -> SdpProblem {
        let mut p = SdpProblem::new(1);
        p.add_inequality(vec![(0, 1.0)], 3.0);
        p.add_psd(AffineSymMap::from_linear(
            2,
            1,
            &DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]),
            |x| DMatrix::identity(2, 2) * x[0],
        ));
        p
    }

    #[test]
    fn a_feasibility_solve_stops_at_a_feasible_iterate_before_convergence() {
        let p = interval_feasibility();
        let converged = p.solve().expect("solves");
        let early = p
            .solve_feasibility(&SolverOptions::default(), |s| Ok((s, true)))
            .expect("solves");
        assert_eq!(converged.report.termination, Termination::Converged);
        assert_eq!(early.report.termination, Termination::Feasible);
        assert_eq!(early.report.status, SolverStatus::CallbackTerminated);
        assert!(early.report.claims_solution());
        assert!(
            early.report.iterations < converged.report.iterations,
            "{} vs {}",
            early.report.iterations,
            converged.report.iterations
        );
        let x = early.x[0];
        assert!((1.0..=3.0).contains(&x), "x = {x}");
    }

    #[test]
    fn a_feasible_iterate_the_caller_rejects_gets_the_converged_solve_counting_both() {
        let p = interval_feasibility();
        let converged = p.solve().expect("solves");
        let mut stages = Vec::new();
        let last = p
            .solve_feasibility(&SolverOptions::default(), |s| {
                stages.push(s.report.clone());
                Ok((s, false))
            })
            .expect("solves");
        assert_eq!(stages.len(), 2, "the first stage's point was rejected");
        assert_eq!(stages[0].termination, Termination::Feasible);
        assert_eq!(last.report.termination, Termination::Converged);
        assert_eq!(last.report.status, converged.report.status);
        assert_eq!(
            last.report.iterations,
            stages[0].iterations + converged.report.iterations
        );
        assert_eq!(
            last.x, converged.x,
            "the second stage is the converged solve"
        );
    }

    #[test]
    fn clarabel_minimizes_trace_over_a_psd_block() {
        // min x0 + x2 s.t. [[x0, x1], [x1, x2]] ⪰ 0, x1 = 1  →  x0 = x2 = 1.
        let mut p = SdpProblem::new(3);
        p.set_objective(vec![1.0, 0.0, 1.0]);
        p.add_equality(vec![(1, 1.0)], 1.0);
        p.add_psd(AffineSymMap::from_linear(
            2,
            3,
            &DMatrix::zeros(2, 2),
            |x| DMatrix::from_row_slice(2, 2, &[x[0], x[1], x[1], x[2]]),
        ));
        let sol = p.solve().expect("solver runs");
        assert_eq!(sol.report.status, SolverStatus::Solved);
        assert!((sol.x[0] - 1.0).abs() < 1e-6 && (sol.x[2] - 1.0).abs() < 1e-6);
    }
}
