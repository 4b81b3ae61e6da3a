//! The `check` job: the assumption report, the dimensions, and the regulator with its
//! extended closed loop when it can be built. Only an invalid scenario is an error.

use serde::{Deserialize, Serialize};

use crate::assumptions::{AssumptionReport, Check, RegulatorEquations, check_assumptions};
use crate::design::{Design, DesignReport, design};
use crate::error::Result;
use crate::scenario::Model;

/// Dimensions of the scenario and its regulator.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DimensionsReport {
    pub n_p: usize,
    pub m: usize,
    pub p: usize,
    pub q: usize,
    pub n_zeta: Option<usize>,
    pub n_z: Option<usize>,
    /// n = n_p + n_ζ + n_z
    pub n: Option<usize>,
}

/// [`CheckReport::lmi_rate_bound`]: the bound at one γ.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct LmiRateBound {
    pub decay_rate: f64,
    pub sampling_rate: f64,
    /// The bound is LMI (23)'s infimum (p = 1: in closed form; p > 1: the infimum refuted
    /// just below by a checked certificate, `infimum.rs`); false when only the modes' bound
    /// is known (p > 1 when the infimum's computation gave no certificate).
    pub infimum: bool,
}

/// The CLI's `check` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CheckReport {
    pub assumptions: Vec<Check>,
    pub dimensions: DimensionsReport,
    /// −max Re eig 𝔄_c (β): > 0 iff 𝔄_c is Hurwitz.
    pub extended_closed_loop_decay: Option<f64>,
    /// max Re eig 𝔄: every observer needs λ ≥ γ + 2 · this.
    pub extended_abscissa: Option<f64>,
    /// At the scenario's γ (when it has one): the λ that LMI (23) must exceed, from all the
    /// modes of 𝔄 (docs/math.md §7; for p = 1 the LMI's infimum, which its λ_min approaches
    /// from above).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lmi_rate_bound: Option<LmiRateBound>,
    pub regulator_equations: Option<RegulatorEquations>,
    pub design: Option<DesignReport>,
    /// Why the regulator could not be built, when it could not.
    pub design_error: Option<String>,
}

/// The λ LMI (23) must exceed at γ: the modes' bound, and for p > 1 the refuted infimum when
/// it is larger (a failure to compute it only leaves the modes' bound).
fn lmi_rate_bound(design: &Design, decay: crate::rates::DecayRate) -> LmiRateBound {
    let bound = crate::lmi::lmi_rate_bound(design, decay);
    let refuted = (design.h2.nrows() > 1)
        .then(|| crate::infimum::infimum(&design.extended, &design.h2, decay).ok())
        .flatten()
        .flatten()
        .and_then(|i| i.lower)
        .filter(|l| l.is_finite());
    LmiRateBound {
        decay_rate: decay.get(),
        sampling_rate: refuted.map_or(bound, |l| l.max(bound)),
        infimum: design.h2.nrows() == 1 || refuted.is_some(),
    }
}

/// Everything `check` reports about a validated model.
pub(super) fn check(model: &Model) -> Result<CheckReport> {
    let AssumptionReport {
        checks,
        regulator_equations,
    } = check_assumptions(model)?;
    let d = model.dims;
    let built = match checks.iter().find(|c| c.blocking && !c.holds) {
        Some(c) => Err(format!("not designed: {} fails", c.name)),
        None => design(model).map_err(|e| e.to_string()),
    };
    let (design, design_error) = match built {
        Ok(des) => (Some(des), None),
        Err(e) => (None, Some(e)),
    };
    Ok(CheckReport {
        assumptions: checks,
        dimensions: DimensionsReport {
            n_p: d.plant_states,
            m: d.inputs,
            p: d.outputs,
            q: d.exosystem_states,
            n_zeta: design.as_ref().map(Design::stabilizer_states),
            n_z: design.as_ref().map(Design::internal_model_states),
            n: design.as_ref().map(|x| x.n),
        },
        extended_closed_loop_decay: design.as_ref().map(|x| x.extended_closed_loop_decay),
        extended_abscissa: design.as_ref().map(|x| x.extended_abscissa),
        lmi_rate_bound: design
            .as_ref()
            .zip(model.decay_rate)
            .map(|(x, g)| lmi_rate_bound(x, g)),
        regulator_equations,
        design: design.as_ref().map(Design::report),
        design_error,
    })
}
