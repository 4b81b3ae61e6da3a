//! The sampling process of a scenario, validated: the kind of renewal process and its shape,
//! at the model's mean rate λ. Drawing its instants is `sampling.rs`'s.

use serde::{Deserialize, Serialize};

use super::spec::{ProcessKind, ProcessSpec};
use crate::error::{CoreError, Result};

/// A validated sampling process.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum SamplingProcess {
    /// Exponential intervals of rate λ (the theory).
    Poisson { rate: f64 },
    /// Every 1/λ.
    Periodic { rate: f64 },
    /// Intervals uniform on [0, 2/λ].
    Uniform { rate: f64 },
    /// Sum of k exponentials of rate kλ.
    Erlang { rate: f64, shape: u32 },
    /// Pareto (heavy tail) with index α > 1 and scale (α − 1)/(α λ).
    Pareto { rate: f64, shape: f64 },
}

impl SamplingProcess {
    /// Validates a process specification at mean rate λ.
    pub fn from_spec(spec: &ProcessSpec, rate: f64) -> Result<Self> {
        let invalid = |message: String| CoreError::Invalid {
            field: "simulation.process.shape".into(),
            message,
        };
        let no_shape = |kind: &str| -> Result<()> {
            match spec.shape {
                None => Ok(()),
                Some(_) => Err(invalid(format!("the {kind} process takes no shape"))),
            }
        };
        Ok(match spec.kind {
            ProcessKind::Poisson => {
                no_shape("poisson")?;
                SamplingProcess::Poisson { rate }
            }
            ProcessKind::Periodic => {
                no_shape("periodic")?;
                SamplingProcess::Periodic { rate }
            }
            ProcessKind::Uniform => {
                no_shape("uniform")?;
                SamplingProcess::Uniform { rate }
            }
            ProcessKind::Erlang => {
                let k = spec
                    .shape
                    .ok_or_else(|| invalid("erlang needs \"shape\": an integer k ≥ 1".into()))?;
                let max = crate::limits::MAX_ERLANG_SHAPE;
                if !(k.is_finite() && k >= 1.0 && k.fract() == 0.0 && k <= f64::from(max)) {
                    return Err(invalid(format!(
                        "erlang shape must be an integer in 1..={max}, got {k}"
                    )));
                }
                SamplingProcess::Erlang {
                    rate,
                    shape: k as u32,
                }
            }
            ProcessKind::Pareto => {
                let a = spec
                    .shape
                    .ok_or_else(|| invalid("pareto needs \"shape\": α > 1".into()))?;
                if !(a.is_finite() && a > 1.0) {
                    return Err(invalid(format!(
                        "pareto shape α must be a finite number > 1 (finite mean), got {a}"
                    )));
                }
                SamplingProcess::Pareto { rate, shape: a }
            }
        })
    }

    pub fn rate(&self) -> f64 {
        match *self {
            SamplingProcess::Poisson { rate }
            | SamplingProcess::Periodic { rate }
            | SamplingProcess::Uniform { rate }
            | SamplingProcess::Erlang { rate, .. }
            | SamplingProcess::Pareto { rate, .. } => rate,
        }
    }

    /// Only Poisson sampling is covered by the LMI and the exact moments.
    pub fn is_theory(&self) -> bool {
        matches!(self, SamplingProcess::Poisson { .. })
    }

    pub fn name(&self) -> String {
        match *self {
            SamplingProcess::Poisson { .. } => "poisson".into(),
            SamplingProcess::Periodic { .. } => "periodic".into(),
            SamplingProcess::Uniform { .. } => "uniform".into(),
            SamplingProcess::Erlang { shape, .. } => format!("erlang (k = {shape})"),
            SamplingProcess::Pareto { shape, .. } => format!("pareto (α = {shape})"),
        }
    }
}
