//! The `verify` job: the exact mean-square verdict of a given design (docs/math.md §7) and its
//! exact trajectories on the scenario's simulation grid.

use serde::{Deserialize, Serialize};

use crate::closed_loop::{FrontEnd, closed_loop};
use crate::engine::statistics::{first_non_finite, first_non_finite_row};
use crate::error::{CoreError, Result};
use crate::moments::{MomentTrajectories, exact_mean_e_p, exact_rates, exact_second_moments};
use crate::scenario::Model;

/// The CLI's `verify` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct VerifyReport {
    /// λ
    pub sampling_rate: f64,
    /// Exact mean-square rate of χ̃ (docs/math.md §7).
    pub ms_decay_rate: f64,
    pub mean_decay_rate: f64,
    pub full_loop_ms_decay_rate: f64,
    pub full_loop_mean_decay_rate: f64,
    pub mean_square_stable: bool,
    pub extended_closed_loop_decay: f64,
    /// λ − 2 max Re eig 𝔄: no (Q, W) of this structure has a larger mean-square rate.
    pub best_possible_ms_decay_rate: f64,
    /// One sentence for people.
    pub verdict: String,
    /// Exact trajectories on the scenario's simulation grid (from its initial state).
    pub time: Vec<f64>,
    pub trajectories: MomentTrajectories,
    /// Why a trajectory is left out (the cost limit of the full state's second moment).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// The first grid time at which an exact trajectory overflowed (an unstable design grows
    /// without bound): `time` and the trajectories end just before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged_at: Option<f64>,
    /// The scenario's sampling process.
    pub process: crate::scenario::SamplingProcess,
    /// The design's exact behaviour under it (docs/math.md §7b; for Poisson these equal the
    /// keys above).
    #[serde(flatten)]
    pub under_process: ProcessAnswer,
}

/// The exact rates of a design under the scenario's sampling process, as `verify` and
/// `simulate` print them.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ProcessAnswer {
    /// r⋆ of E‖χ̃‖² (absent: no exponential rate, e.g. Pareto; or deadbeat).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub process_ms_decay_rate: Option<f64>,
    /// The rate of ‖E χ̃‖, where it is exactly computable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub process_mean_decay_rate: Option<f64>,
    pub process_mean_square_stable: bool,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub process_deadbeat: bool,
    pub process_verdict: String,
}

impl ProcessAnswer {
    pub(crate) fn of(
        design: &crate::design::Design,
        q: &nalgebra::DMatrix<f64>,
        w: &nalgebra::DMatrix<f64>,
        process: crate::scenario::SamplingProcess,
    ) -> Result<Self> {
        let r = crate::renewal::process_rates(design, q, w, &process)?;
        Ok(Self {
            process_ms_decay_rate: r.ms_decay_rate,
            process_mean_decay_rate: r.mean_decay_rate,
            process_mean_square_stable: r.mean_square_stable,
            process_deadbeat: r.deadbeat,
            process_verdict: r.verdict,
        })
    }
}

pub(super) fn verify(model: &Model) -> Result<VerifyReport> {
    let design = super::prepare(model)?;
    let plan = super::cost::exact_moments(model, &design)?;
    let Some((q, w)) = &model.observer else {
        return Err(CoreError::invalid(
            "observer",
            "verify needs a given observer {\"Q\": n×p, \"W\": p×p}",
        ));
    };
    let rate = model.sampling_rate;
    let exact = exact_rates(&design, q, w, rate)?;
    let best = design.best_possible_ms_decay_rate(rate);
    let verdict = if exact.mean_square_stable {
        format!(
            "mean-square stable: E‖χ̃‖² decays at rate {:.4} (the full loop at {:.4}); no observer of this structure exceeds {:.4} at λ = {rate}",
            exact.ms_decay_rate, exact.full_loop_ms_decay_rate, best
        )
    } else {
        let mut v = format!(
            "NOT mean-square stable at λ = {rate}: the second moment grows at rate {:.4} (mean {})",
            -exact.full_loop_ms_decay_rate,
            if exact.full_loop_mean_decay_rate > 0.0 {
                "decays".to_string()
            } else {
                format!("grows at rate {:.4}", -exact.full_loop_mean_decay_rate)
            }
        );
        if let Some(why) = design.instability() {
            v.push_str("; ");
            v.push_str(&why);
        }
        v
    };
    let sim = &model.simulation;
    let cl = closed_loop(&design, Some((q, w)), &design.plant, FrontEnd::Observer)?;
    let s0 = cl.initial_state(&sim.x_p0, &sim.w0);
    let (ms_chi_tilde, ms_full_state) = exact_second_moments(
        &design,
        q,
        w,
        rate,
        &cl,
        &s0,
        sim.step,
        sim.steps,
        plan.full_state,
    )?
    .map_or((None, None), |(c, f)| (Some(c), f));
    let mut trajectories = MomentTrajectories {
        mean_e_p: exact_mean_e_p(&cl, rate, &s0, sim.step, sim.steps)?,
        ms_chi_tilde,
        ms_full_state,
    };
    let mut time = sim.time_grid();
    let end = [
        first_non_finite_row(&trajectories.mean_e_p),
        trajectories
            .ms_chi_tilde
            .as_deref()
            .map_or(usize::MAX, first_non_finite),
        trajectories
            .ms_full_state
            .as_deref()
            .map_or(usize::MAX, first_non_finite),
    ]
    .into_iter()
    .min()
    .unwrap_or(usize::MAX);
    let diverged_at = time.get(end).copied();
    if diverged_at.is_some() {
        time.truncate(end);
        trajectories.mean_e_p.truncate(end);
        for series in [
            &mut trajectories.ms_chi_tilde,
            &mut trajectories.ms_full_state,
        ]
        .into_iter()
        .flatten()
        {
            series.truncate(end);
        }
    }
    Ok(VerifyReport {
        sampling_rate: rate.get(),
        ms_decay_rate: exact.ms_decay_rate,
        mean_decay_rate: exact.mean_decay_rate,
        full_loop_ms_decay_rate: exact.full_loop_ms_decay_rate,
        full_loop_mean_decay_rate: exact.full_loop_mean_decay_rate,
        mean_square_stable: exact.mean_square_stable,
        extended_closed_loop_decay: design.extended_closed_loop_decay,
        best_possible_ms_decay_rate: best,
        verdict,
        time,
        trajectories,
        notes: plan.note.into_iter().collect(),
        diverged_at,
        process: sim.process,
        under_process: ProcessAnswer::of(&design, q, w, sim.process)?,
    })
}
