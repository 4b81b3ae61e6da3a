//! The cost model: what a job will cost, checked before any work against the documented
//! limits (docs/scenario.md, "Limits"), with an error naming the field to change. What cannot
//! be known in advance is capped while working: sample instants are counted as they are drawn
//! ([`EventLimits`]), and every iteration (QR, Riccati, interior point, bisection) has a bound.

use crate::design::Design;
use crate::error::{CoreError, Result};
use crate::limits::{
    MAX_CURVE_WORK, MAX_DISPLAYED_VALUES, MAX_ENGINE_WORK, MAX_MEAN_SAMPLES_PER_STEP,
    MAX_MOMENT_WORK, MAX_SAMPLES, MAX_SAMPLES_PER_STEP, MAX_STORED_VALUES,
    TYPICAL_SOLVES_PER_POINT,
};
use crate::sampling::{EventCap, EventLimits, SamplingProcess};
use crate::scenario::Model;

fn refuse(field: &str, message: String) -> CoreError {
    CoreError::invalid(field, message)
}

/// Work of an exact second-moment trajectory of a `d`-state system on `steps` grid steps:
/// (steps + 5 D) × D² with D = d(d + 1)/2.
fn moment_work(d: usize, steps: usize) -> f64 {
    let d = d as f64;
    let dim = d * (d + 1.0) / 2.0;
    (steps as f64 + 5.0 * dim) * dim * dim
}

/// Which exact second-moment trajectories `verify` and `simulate` compute: E‖χ̃‖² always
/// (it fits any grid within the limits), E‖x̃‖² of the full error state (x̃_α, χ̃) when it
/// fits the budget.
pub(super) struct MomentPlan {
    pub full_state: bool,
    /// Why the full state's trajectory is left out, for the answer's notes.
    pub note: Option<String>,
}

pub(super) fn exact_moments(model: &Model, design: &Design) -> Result<MomentPlan> {
    let sim = &model.simulation;
    let (n, p) = (design.n, design.dims.outputs);
    let chi = moment_work(n + p, sim.steps);
    if chi > MAX_MOMENT_WORK {
        return Err(refuse(
            "simulation.step",
            format!(
                "the exact second moment of χ̃ on {} grid points needs {chi:.1e} operations, beyond the limit of {MAX_MOMENT_WORK:.0e}; use a coarser step or a shorter horizon",
                sim.steps + 1
            ),
        ));
    }
    let full = moment_work(2 * n + p, sim.steps);
    Ok(if full <= MAX_MOMENT_WORK {
        MomentPlan {
            full_state: true,
            note: None,
        }
    } else {
        MomentPlan {
            full_state: false,
            note: Some(format!(
                "The exact E‖x̃‖² of the {}-state error system on {} grid points would need {full:.1e} operations (limit {MAX_MOMENT_WORK:.0e}): it is left out; E‖χ̃‖² is exact. A coarser step or a shorter horizon brings it back.",
                2 * n + p,
                sim.steps + 1
            )),
        }
    })
}

/// A Monte-Carlo run fits every budget; returns the caps to enforce while drawing.
pub(super) fn simulation(model: &Model, design: &Design) -> Result<EventLimits> {
    let sim = &model.simulation;
    let p = design.dims.outputs;
    if sim.paths.saturating_mul(sim.steps + 1).saturating_mul(p) > MAX_STORED_VALUES {
        return Err(refuse(
            "simulation.paths",
            format!(
                "{} paths × {} times × {p} outputs exceed the limit of {MAX_STORED_VALUES} stored values; use fewer paths or a coarser step",
                sim.paths,
                sim.steps + 1
            ),
        ));
    }
    let rate = model.sampling_rate.get();
    let per_step = rate * sim.step;
    if per_step > MAX_MEAN_SAMPLES_PER_STEP {
        return Err(refuse(
            "simulation.step",
            format!(
                "λ·h = {per_step:.3} samples per grid step on average; at most {MAX_MEAN_SAMPLES_PER_STEP}: use a step of at most {:.3e} s",
                MAX_MEAN_SAMPLES_PER_STEP / rate
            ),
        ));
    }
    let expected = rate * sim.horizon * sim.paths as f64;
    if expected > MAX_SAMPLES as f64 {
        return Err(refuse(
            "simulation.paths",
            format!(
                "λ × horizon × paths = {expected:.3e} expected samples exceed the limit of {MAX_SAMPLES}; use fewer paths, a shorter horizon or a lower rate"
            ),
        ));
    }
    let (m, np) = (design.dims.inputs, design.dims.plant_states);
    let displayed = sim.displayed * (sim.steps + 1) * (4 * p + m + np);
    if displayed > MAX_DISPLAYED_VALUES {
        return Err(refuse(
            "simulation.displayed_paths",
            format!(
                "{} displayed paths × {} times hold {displayed} values, beyond the limit of {MAX_DISPLAYED_VALUES}; display fewer paths or use a coarser step",
                sim.displayed,
                sim.steps + 1
            ),
        ));
    }
    // The state s = (x_p, ζ, z, χ, w) of the observer loop.
    let dim = (np
        + design.stabilizer_states()
        + design.internal_model_states()
        + design.n
        + p
        + design.dims.exosystem_states) as f64;
    let front_ends = if sim.baseline { 2.0 } else { 1.0 };
    let work = sim.paths as f64 * sim.steps as f64 * dim * dim * front_ends;
    if work > MAX_ENGINE_WORK {
        return Err(refuse(
            "simulation.paths",
            format!(
                "{} paths × {} steps of a {dim}-state loop need {work:.1e} operations, beyond the limit of {MAX_ENGINE_WORK:.0e}; use fewer paths or a coarser step",
                sim.paths, sim.steps
            ),
        ));
    }
    Ok(EventLimits {
        total: MAX_SAMPLES,
        per_step: MAX_SAMPLES_PER_STEP,
        step: sim.step,
    })
}

/// A λ(γ) curve of `points` points fits the work budget (docs/scenario.md, limits).
pub(super) fn curve(design: &Design, points: usize) -> Result<()> {
    let d = design.n + design.dims.outputs;
    let weight = crate::lmi::solve_weight(d);
    let work = points as f64 * TYPICAL_SOLVES_PER_POINT * weight;
    if work > MAX_CURVE_WORK {
        let most = (MAX_CURVE_WORK / (TYPICAL_SOLVES_PER_POINT * weight))
            .floor()
            .max(1.0);
        return Err(refuse(
            "curve.points",
            format!(
                "{points} points of LMI (23) of size n + p = {d} would take about {:.0} solves, beyond the work limit; at most {most} points for this design",
                points as f64 * TYPICAL_SOLVES_PER_POINT
            ),
        ));
    }
    Ok(())
}

/// The error of a cap reached while drawing the sample instants.
pub(super) fn event_cap_error(cap: EventCap, process: &SamplingProcess) -> CoreError {
    // A burst of samples is the process's doing; too many in all, the run's size.
    let shape_field = match process {
        SamplingProcess::Pareto { .. } => "simulation.process.shape",
        _ => "sampling.rate",
    };
    match cap {
        EventCap::Total { path, time } => refuse(
            "simulation.paths",
            format!(
                "more than {MAX_SAMPLES} sample instants were drawn (the limit was reached on path {path} at t = {time:.4} s; the {} process draws far more than λ × horizon per path); use fewer paths or a shorter horizon",
                process.name()
            ),
        ),
        EventCap::PerStep { path, time } => refuse(
            shape_field,
            format!(
                "path {path} has more than {MAX_SAMPLES_PER_STEP} samples within the grid step ending near t = {time:.4} s (the {} process draws bursts of very short intervals); the grid must resolve the sampling: use a smaller step or another process",
                process.name()
            ),
        ),
    }
}
