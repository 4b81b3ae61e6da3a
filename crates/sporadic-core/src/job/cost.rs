//! The cost model: what a job will cost, checked before any work against the documented
//! limits (docs/scenario.md, "Limits"), with an error naming the field to change. What cannot
//! be known in advance is capped while working: sample instants are counted as they are drawn
//! ([`EventLimits`]), and every iteration (QR, Riccati, interior point, bisection) has a bound.

use crate::design::Design;
use crate::error::{CoreError, Result};
use crate::limits::{
    MAX_DISPLAYED_VALUES, MAX_ENGINE_WORK, MAX_MEAN_SAMPLES_PER_STEP, MAX_MOMENT_WORK, MAX_SAMPLES,
    MAX_SAMPLES_PER_STEP,
};
use crate::sampling::{EventCap, EventLimits, SamplingProcess};
use crate::scenario::Model;

fn refuse(field: &str, message: String) -> CoreError {
    CoreError::invalid(field, message)
}

/// Multiply-adds of the exact second moments on the grid: (steps + 30 D) × D², D the
/// half-vectorized dimension of the full error state (x̃_α, χ̃) of size 2n + p.
fn moment_work(design: &Design, steps: usize) -> f64 {
    let d = (2 * design.n + design.dims.outputs) as f64;
    let dim = d * (d + 1.0) / 2.0;
    (steps as f64 + 30.0 * dim) * dim * dim
}

/// The exact trajectories of `verify` and `simulate` fit the budget.
pub(super) fn exact_moments(model: &Model, design: &Design) -> Result<()> {
    let sim = &model.simulation;
    let work = moment_work(design, sim.steps);
    if work > MAX_MOMENT_WORK {
        return Err(refuse(
            "simulation.step",
            format!(
                "the exact second moments on {} grid points of a {}-state error system need {work:.1e} operations, beyond the limit of {MAX_MOMENT_WORK:.0e}; use a coarser step or a shorter horizon",
                sim.steps + 1,
                2 * design.n + design.dims.outputs
            ),
        ));
    }
    Ok(())
}

/// A Monte-Carlo run fits every budget; returns the caps to enforce while drawing.
pub(super) fn simulation(model: &Model, design: &Design) -> Result<EventLimits> {
    let sim = &model.simulation;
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
    let (p, m, np) = (
        design.dims.outputs,
        design.dims.inputs,
        design.dims.plant_states,
    );
    let displayed = sim.displayed * (sim.steps + 1) * (2 * p + m + np);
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
    if sim.process.is_theory() && sim.true_plant.is_none() {
        exact_moments(model, design)?;
    }
    Ok(EventLimits {
        total: MAX_SAMPLES,
        per_step: MAX_SAMPLES_PER_STEP,
        step: sim.step,
    })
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
