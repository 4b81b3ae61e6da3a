//! The `synth` job: one design of the hybrid observer at the model's (λ, γ).

use crate::error::{CoreError, Result};
use crate::progress::Progress;
use crate::rates::DecayRate;
use crate::scenario::Model;
use crate::synthesis::{SynthesisReport, synthesize};

/// γ of the model, or the error naming the field that would give it.
pub(super) fn required_decay_rate(model: &Model) -> Result<DecayRate> {
    model.decay_rate.ok_or_else(|| {
        CoreError::invalid(
            "synthesis.decay_rate",
            "no decay rate γ was given; the scenario or the request must set it",
        )
    })
}

pub(super) fn run(model: &Model, progress: &mut dyn FnMut(Progress)) -> Result<SynthesisReport> {
    let design = super::prepare(model)?;
    let gamma = required_decay_rate(model)?;
    progress(Progress::new(0.0, "solving LMI (23)"));
    synthesize(&design, model.sampling_rate, gamma, model.margin)
}
