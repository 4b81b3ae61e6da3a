//! The two rates every computation is parametrized by, as types that cannot be swapped:
//! λ, the mean sampling rate, and γ, the mean-square decay rate asked of the estimation error
//! (docs/math.md, "Conventions"). Both are in 1/s. Validation (finite, positive) happens once,
//! in the scenario model; these wrappers only carry the meaning.

use serde::{Deserialize, Serialize};

/// λ: mean sampling rate (1/s); for Poisson sampling the rate of the exponential intervals.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(transparent)]
pub struct SamplingRate(pub f64);

/// γ: mean-square decay rate (1/s), E‖χ̃(t)‖² ≤ c e^{−γt} ‖χ̃(0)‖².
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(transparent)]
pub struct DecayRate(pub f64);

impl SamplingRate {
    pub fn get(self) -> f64 {
        self.0
    }
}

impl DecayRate {
    pub fn get(self) -> f64 {
        self.0
    }
}

impl std::fmt::Display for SamplingRate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::fmt::Display for DecayRate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}
