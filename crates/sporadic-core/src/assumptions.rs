//! The standing assumptions of docs/math.md §1 as a report, not a panic: PBH stabilizability and
//! detectability of the plant, non-resonance of the plant with the exosystem, neutral
//! stability of S (with Jordan blocks reported and allowed), and the regulator equations
//! X_p S = A_p X_p + B_p R + E_p, C_p X_p = F_p.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::linalg::{
    complexify, eigenvalue_clusters, kron, rank, relative_min_singular_value_complex,
};
use crate::scenario::{Model, Plant, Rows, rows_of};

/// Singular values below this fraction of the largest count as zero in rank tests.
pub(crate) const RANK_TOLERANCE: f64 = 1e-9;

/// One check of the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Check {
    pub name: String,
    /// The scenario fields the check is about (e.g. `plant.A`, `plant.B`).
    pub fields: Vec<String>,
    pub holds: bool,
    /// When false, the check failing does not prevent a design (it is reported as a warning).
    pub blocking: bool,
    pub detail: String,
}

/// Solution of the regulator equations (docs/math.md §1, [eq:4]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegulatorEquations {
    /// X_p (n_p × q): the manifold x_p = X_p w on which e_p = 0.
    pub x_p: Rows,
    /// R (m × q): the steady-state input u = R w (not the R = W + H2 Q of the observer).
    pub steady_state_input: Rows,
    /// max |residual| of both equations.
    pub residual: f64,
    /// The solution is unique (m = p and non-resonance); otherwise it is the least-norm one.
    pub unique: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AssumptionReport {
    pub checks: Vec<Check>,
    pub regulator_equations: Option<RegulatorEquations>,
}

impl AssumptionReport {
    /// The first blocking check that fails, as the error a design step returns.
    pub fn require(&self) -> Result<()> {
        match self.checks.iter().find(|c| c.blocking && !c.holds) {
            None => Ok(()),
            Some(c) => Err(CoreError::Assumption {
                name: c.name.clone(),
                fields: c.fields.clone(),
                detail: c.detail.clone(),
            }),
        }
    }
}

/// Formats a complex eigenvalue for messages: `0.8`, `±1i`, `-0.5±2i`.
pub(crate) fn format_eigenvalue(re: f64, im: f64) -> String {
    let r = if re.abs() < 1e-12 { 0.0 } else { re };
    if im.abs() < 1e-12 {
        format!("{}", round_sig(r))
    } else if r == 0.0 {
        format!("±{}i", round_sig(im.abs()))
    } else {
        format!("{}±{}i", round_sig(r), round_sig(im.abs()))
    }
}

fn round_sig(x: f64) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    let scale = 10f64.powi(6 - x.abs().log10().ceil() as i32);
    (x * scale).round() / scale
}

fn shifted(a: &DMatrix<f64>, re: f64, im: f64) -> DMatrix<Complex<f64>> {
    let n = a.nrows();
    complexify(a) - DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(re, im)
}

fn hstack_c(a: &DMatrix<Complex<f64>>, b: &DMatrix<f64>) -> DMatrix<Complex<f64>> {
    let mut out = DMatrix::zeros(a.nrows(), a.ncols() + b.ncols());
    out.view_mut((0, 0), a.shape()).copy_from(a);
    out.view_mut((0, a.ncols()), b.shape())
        .copy_from(&complexify(b));
    out
}

/// PBH test at the eigenvalues of `a` with Re ≥ −`shift`: returns the first eigenvalue at
/// which [A − sI, B] loses rank (stabilizability; pass Aᵀ, Cᵀ for detectability). Each
/// eigenvalue is taken as the mean of its cluster ([`eigenvalue_clusters`]), which is accurate
/// even for a defective one, so the rank test sees the exact eigenvalue.
pub(crate) fn pbh_failure(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    shift: f64,
) -> Result<Option<(f64, f64)>> {
    for c in eigenvalue_clusters(a)? {
        if c.re < -shift - 1e-12 * (1.0 + a.amax()) {
            continue;
        }
        let m = hstack_c(&shifted(a, c.re, c.im), b);
        if relative_min_singular_value_complex(&m) < RANK_TOLERANCE * 10.0 {
            return Ok(Some((c.re, c.im)));
        }
    }
    Ok(None)
}

/// Neutral stability of S: eigenvalues on the imaginary axis, and the size of the largest
/// Jordan block of each (1 = semisimple).
pub(crate) struct ExosystemModes {
    /// (Re, Im ≥ 0, largest Jordan block) per distinct eigenvalue.
    pub modes: Vec<(f64, f64, usize)>,
}

/// Largest Jordan block of each distinct eigenvalue of S: the smallest k with
/// rank (S − sI)^k = rank (S − sI)^{k+1}.
pub(crate) fn exosystem_modes(s: &DMatrix<f64>) -> Result<ExosystemModes> {
    let q = s.nrows();
    let mut modes = Vec::new();
    for c in eigenvalue_clusters(s)? {
        // The cluster mean is the exact (defective) eigenvalue to rounding: rank tests there.
        let base = shifted(s, c.re, c.im);
        let mut power = DMatrix::<Complex<f64>>::identity(q, q);
        let mut prev_rank = q;
        let mut index = 0;
        for k in 1..=c.multiplicity.min(q) {
            power = &power * &base;
            let r = crate::linalg::rank_complex(&power, 1e-8);
            if r == prev_rank {
                break;
            }
            prev_rank = r;
            index = k;
        }
        modes.push((c.re, c.im, index.max(1)));
    }
    Ok(ExosystemModes { modes })
}

/// Runs every check of docs/math.md §1 on a validated model.
pub fn check_assumptions(model: &Model) -> Result<AssumptionReport> {
    let Plant { a, b, c, .. } = &model.plant;
    let mut checks = Vec::new();

    let stab = pbh_failure(a, b, 0.0)?;
    checks.push(Check {
        name: "stabilizable (A_p, B_p)".into(),
        fields: fields(&["plant.A", "plant.B"]),
        holds: stab.is_none(),
        blocking: true,
        detail: match stab {
            None => "PBH: rank [A_p − sI, B_p] = n_p at every eigenvalue with Re s ≥ 0".into(),
            Some((re, im)) => format!(
                "the mode s = {} of A_p is not reachable from u (rank [A_p − sI, B_p] < n_p)",
                format_eigenvalue(re, im)
            ),
        },
    });
    let det = pbh_failure(&a.transpose(), &c.transpose(), 0.0)?;
    checks.push(Check {
        name: "detectable (A_p, C_p)".into(),
        fields: fields(&["plant.A", "plant.C"]),
        holds: det.is_none(),
        blocking: true,
        detail: match det {
            None => "PBH: rank [A_p − sI; C_p] = n_p at every eigenvalue with Re s ≥ 0".into(),
            Some((re, im)) => format!(
                "the mode s = {} of A_p is not seen by y_p (rank [A_p − sI; C_p] < n_p)",
                format_eigenvalue(re, im)
            ),
        },
    });

    let modes = exosystem_modes(&model.exosystem)?;
    checks.push(non_resonance(model, &modes)?);
    checks.push(neutral_stability(&modes));

    let regulator_equations = solve_regulator_equations(model).ok();
    Ok(AssumptionReport {
        checks,
        regulator_equations,
    })
}

fn fields(names: &[&str]) -> Vec<String> {
    names.iter().map(|n| n.to_string()).collect()
}

fn non_resonance(model: &Model, modes: &ExosystemModes) -> Result<Check> {
    let Plant { a, b, c, .. } = &model.plant;
    let (np, m, p) = (
        model.dims.plant_states,
        model.dims.inputs,
        model.dims.outputs,
    );
    let name = "non-resonance [[A_p − sI, B_p], [C_p, 0]], s ∈ σ(S)".to_string();
    if m < p {
        return Ok(Check {
            name,
            fields: fields(&["plant.A", "plant.B", "plant.C", "exosystem.S"]),
            holds: false,
            blocking: true,
            detail: format!(
                "m = {m} inputs cannot regulate p = {p} outputs: the matrix has rank ≤ n_p + m < n_p + p"
            ),
        });
    }
    let mut parts = Vec::new();
    for &(re, im, _) in &modes.modes {
        let mut mat = DMatrix::<Complex<f64>>::zeros(np + p, np + m);
        mat.view_mut((0, 0), (np, np))
            .copy_from(&shifted(a, re, im));
        mat.view_mut((0, np), (np, m)).copy_from(&complexify(b));
        mat.view_mut((np, 0), (p, np)).copy_from(&complexify(c));
        let r = crate::linalg::rank_complex(&mat, RANK_TOLERANCE);
        let s = format_eigenvalue(re, im);
        if r < np + p {
            return Ok(Check {
                name,
                fields: fields(&["plant.A", "plant.B", "plant.C", "exosystem.S"]),
                holds: false,
                blocking: true,
                detail: format!(
                    "resonance at s = {s}: rank {r} < n_p + p = {}; a transmission zero of the plant sits on an exosystem mode, so the regulator equations have no solution",
                    np + p
                ),
            });
        }
        parts.push(format!("s = {s}: rank {r}"));
    }
    Ok(Check {
        name,
        fields: fields(&["plant.A", "plant.B", "plant.C", "exosystem.S"]),
        holds: true,
        blocking: true,
        detail: format!("full row rank n_p + p = {} ({})", np + p, parts.join("; ")),
    })
}

fn neutral_stability(modes: &ExosystemModes) -> Check {
    let name = "exosystem S neutrally stable".to_string();
    let tol = 1e-7;
    let unstable: Vec<String> = modes
        .modes
        .iter()
        .filter(|m| m.0 > tol)
        .map(|m| format_eigenvalue(m.0, m.1))
        .collect();
    if !unstable.is_empty() {
        return Check {
            name,
            fields: fields(&["exosystem.S"]),
            holds: false,
            blocking: true,
            detail: format!(
                "eigenvalues with Re s > 0 ({}): the exosystem signals grow exponentially, outside the theory",
                unstable.join(", ")
            ),
        };
    }
    let stable: Vec<String> = modes
        .modes
        .iter()
        .filter(|m| m.0 < -tol)
        .map(|m| format_eigenvalue(m.0, m.1))
        .collect();
    let jordan: Vec<String> = modes
        .modes
        .iter()
        .filter(|m| m.2 > 1)
        .map(|m| {
            format!(
                "block of size {} at s = {}",
                m.2,
                format_eigenvalue(m.0, m.1)
            )
        })
        .collect();
    if !jordan.is_empty() {
        return Check {
            name,
            fields: fields(&["exosystem.S"]),
            holds: false,
            blocking: false,
            detail: format!(
                "Jordan {} (polynomial signals such as a ramp): S is not neutrally stable in the strict sense, but the internal model copies the minimal polynomial with its multiplicity, so e_p → 0 still holds; allowed, as the paper's Example 2 does",
                jordan.join(", ")
            ),
        };
    }
    if !stable.is_empty() {
        return Check {
            name,
            fields: fields(&["exosystem.S"]),
            holds: false,
            blocking: false,
            detail: format!(
                "decaying modes ({}) are not neutrally stable; they are harmless to regulation and are modelled anyway",
                stable.join(", ")
            ),
        };
    }
    Check {
        name,
        fields: fields(&["exosystem.S"]),
        holds: true,
        blocking: true,
        detail: "all eigenvalues on the imaginary axis and semisimple".into(),
    }
}

/// Solves X_p S = A_p X_p + B_p R + E_p, C_p X_p = F_p by the Kronecker form, least-norm
/// when not unique; fails when no solution exists (resonance).
pub(crate) fn solve_regulator_equations(model: &Model) -> Result<RegulatorEquations> {
    let Plant { a, b, e, c, f } = &model.plant;
    let s = &model.exosystem;
    let (np, m, p, q) = (
        model.dims.plant_states,
        model.dims.inputs,
        model.dims.outputs,
        model.dims.exosystem_states,
    );
    let iq = DMatrix::identity(q, q);
    let inp = DMatrix::identity(np, np);
    let (rows, cols) = (np * q + p * q, np * q + m * q);
    let mut op = DMatrix::zeros(rows, cols);
    op.view_mut((0, 0), (np * q, np * q))
        .copy_from(&(kron(&s.transpose(), &inp) - kron(&iq, a)));
    op.view_mut((0, np * q), (np * q, m * q))
        .copy_from(&-kron(&iq, b));
    op.view_mut((np * q, 0), (p * q, np * q))
        .copy_from(&kron(&iq, c));
    let mut rhs = DVector::zeros(rows);
    rhs.rows_mut(0, np * q).copy_from_slice(e.as_slice());
    rhs.rows_mut(np * q, p * q).copy_from_slice(f.as_slice());
    let full_rank = rank(&op, RANK_TOLERANCE)? == cols;
    let sol = op
        .clone()
        .svd(true, true)
        .solve(&rhs, RANK_TOLERANCE * op.amax().max(1.0))
        .map_err(|e| CoreError::Numerical(format!("regulator equations: {e}")))?;
    let residual = (&op * &sol - &rhs).amax();
    if residual > 1e-8 * (1.0 + rhs.amax()) {
        return Err(CoreError::Assumption {
            name: "regulator equations".into(),
            fields: fields(&["plant", "exosystem.S"]),
            detail: format!("no solution (least-squares residual {residual:.2e})"),
        });
    }
    let xp = DMatrix::from_column_slice(np, q, &sol.as_slice()[..np * q]);
    let r = DMatrix::from_column_slice(m, q, &sol.as_slice()[np * q..]);
    Ok(RegulatorEquations {
        x_p: rows_of(&xp),
        steady_state_input: rows_of(&r),
        residual,
        unique: full_rank,
    })
}
