//! The scenario file, format v1 (docs/scenario.md): serde types that mirror the JSON, with
//! the documented defaults. Unknown keys are refused (`deny_unknown_fields`); validation into
//! matrices of consistent dimensions is in [`super::model`].

use serde::{Deserialize, Serialize};

/// A matrix as JSON writes it: an array of rows.
pub type Rows = Vec<Vec<f64>>;

/// The current (and only) format version.
pub const FORMAT_VERSION: u32 = 1;

fn default_version() -> u32 {
    FORMAT_VERSION
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default = "default_version")]
    pub version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub plant: PlantSpec,
    pub exosystem: ExosystemSpec,
    pub sampling: SamplingSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub internal_model: Option<InternalModelSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stabilizer: Option<StabilizerSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<DesignSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer: Option<ObserverSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub synthesis: Option<SynthesisSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulation: Option<SimulationSpec>,
}

/// x_p' = A x_p + B u + E w,  y_p = C x_p,  y_w = F w.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    #[serde(rename = "A")]
    pub a: Rows,
    #[serde(rename = "B")]
    pub b: Rows,
    #[serde(rename = "E")]
    pub e: Rows,
    #[serde(rename = "C")]
    pub c: Rows,
    #[serde(rename = "F")]
    pub f: Rows,
}

/// w' = S w.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExosystemSpec {
    #[serde(rename = "S")]
    pub s: Rows,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplingSpec {
    /// λ, the Poisson rate of the sampling instants (1/s).
    pub rate: f64,
}

/// z' = G1 z + G2 ê_p, u_G = K z.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InternalModelSpec {
    #[serde(rename = "G1")]
    pub g1: Rows,
    #[serde(rename = "G2")]
    pub g2: Rows,
    #[serde(rename = "K")]
    pub k: Rows,
}

/// ζ' = A ζ + B u_G, u = C ζ + D u_G.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StabilizerSpec {
    #[serde(rename = "A")]
    pub a: Rows,
    #[serde(rename = "B")]
    pub b: Rows,
    #[serde(rename = "C")]
    pub c: Rows,
    #[serde(rename = "D")]
    pub d: Rows,
}

/// Settings of the automatic design (docs/math.md §4) when the scenario gives no stabilizer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Decay (on ‖x‖, 1/s) placed for A + B C_ζ.
    #[serde(default = "default_control_decay")]
    pub control_decay: f64,
    /// Decay (on ‖x‖, 1/s) placed for A − B_ζ C.
    #[serde(default = "default_estimation_decay")]
    pub estimation_decay: f64,
    /// D_ζ (m × m); zero when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedthrough: Option<Rows>,
}

pub fn default_control_decay() -> f64 {
    0.5
}

pub fn default_estimation_decay() -> f64 {
    1.0
}

impl Default for DesignSpec {
    fn default() -> Self {
        Self {
            control_decay: default_control_decay(),
            estimation_decay: default_estimation_decay(),
            feedthrough: None,
        }
    }
}

/// A given hybrid observer design (Q, W) to verify or simulate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverSpec {
    #[serde(rename = "Q")]
    pub q: Rows,
    #[serde(rename = "W")]
    pub w: Rows,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthesisSpec {
    /// γ, the mean-square decay rate asked of χ̃.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decay_rate: Option<f64>,
    /// ε: the LMI must hold with −ε I on its right-hand side (P ⪰ I normalizes the scale).
    #[serde(default = "default_margin")]
    pub margin: f64,
}

pub fn default_margin() -> f64 {
    1e-3
}

/// Monte-Carlo settings (docs/math.md §8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    #[serde(default = "default_horizon")]
    pub horizon: f64,
    #[serde(default = "default_paths")]
    pub paths: usize,
    #[serde(default = "default_seed")]
    pub seed: u64,
    #[serde(default = "default_step")]
    pub step: f64,
    #[serde(default)]
    pub process: ProcessSpec,
    #[serde(default)]
    pub baseline: Baseline,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<InitialSpec>,
    /// Project extension: standard deviation of white noise added to each sampled y_p.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurement_noise: Option<f64>,
    /// Project extension: the plant the simulation runs, when it differs from the design model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_plant: Option<PlantSpec>,
}

pub fn default_horizon() -> f64 {
    20.0
}
pub fn default_paths() -> usize {
    200
}
pub fn default_seed() -> u64 {
    1
}
pub fn default_step() -> f64 {
    0.01
}

impl Default for SimulationSpec {
    fn default() -> Self {
        Self {
            horizon: default_horizon(),
            paths: default_paths(),
            seed: default_seed(),
            step: default_step(),
            process: ProcessSpec::default(),
            baseline: Baseline::default(),
            initial: None,
            measurement_noise: None,
            true_plant: None,
        }
    }
}

/// The renewal process of the sampling instants, all with mean interval 1/λ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ProcessSpec {
    pub kind: ProcessKind,
    /// Erlang k ≥ 1 (integer) or Pareto α > 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ProcessKind {
    #[default]
    Poisson,
    Periodic,
    Uniform,
    Erlang,
    Pareto,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Baseline {
    #[default]
    None,
    /// The same regulator fed by a zero-order hold of the last sample.
    Zoh,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_p: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w: Option<Vec<f64>>,
}
