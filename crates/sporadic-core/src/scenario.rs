//! The scenario file (format v1, `docs/scenario.md`): serde types that mirror the JSON, and
//! their validation into a [`Model`] of nalgebra matrices with consistent dimensions.
//!
//! Unknown keys are rejected with their path (`serde_path_to_error`), every matrix is checked
//! for shape and finiteness with an error naming the field and the expected shape, and sizes
//! are bounded so that every job stays interactive ([`Limits`]).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};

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

/// Settings of the automatic design (MATH.md §4) when the scenario gives no stabilizer.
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

/// Monte-Carlo settings (MATH.md §8).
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

/// Size bounds that keep every job interactive. The exact second-moment operator of χ̃ has
/// dimension (n+p)(n+p+1)/2 and its eigenvalues cost the cube of that, so the bound on the
/// regulator's state n is the binding one.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Limits {
    /// n_p, plant states.
    pub plant_states: usize,
    /// m, inputs.
    pub inputs: usize,
    /// p, regulated outputs.
    pub outputs: usize,
    /// q, exosystem states.
    pub exosystem_states: usize,
    /// n = n_p + n_ζ + n_z, the state of the extended closed loop 𝔄_c.
    pub closed_loop_states: usize,
}

/// The documented limits (docs/scenario.md).
pub const LIMITS: Limits = Limits {
    plant_states: 12,
    inputs: 4,
    outputs: 4,
    exosystem_states: 6,
    closed_loop_states: 24,
};

/// Dimensions of a validated scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dimensions {
    /// n_p
    pub plant_states: usize,
    /// m
    pub inputs: usize,
    /// p
    pub outputs: usize,
    /// q
    pub exosystem_states: usize,
}

/// The plant and exosystem of a validated scenario as matrices.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub e: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub f: DMatrix<f64>,
}

/// (G1, G2, K)
pub type InternalModelMatrices = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);
/// (A_ζ, B_ζ, C_ζ, D_ζ)
pub type StabilizerMatrices = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

/// A validated scenario: every matrix finite and of consistent shape, every rate positive.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub dims: Dimensions,
    pub plant: Plant,
    /// S
    pub exosystem: DMatrix<f64>,
    /// λ
    pub sampling_rate: f64,
    /// (G1, G2, K) when given.
    pub internal_model: Option<InternalModelMatrices>,
    /// (A_ζ, B_ζ, C_ζ, D_ζ) when given.
    pub stabilizer: Option<StabilizerMatrices>,
    pub design: DesignSettings,
    /// (Q, W) when given; their shapes are checked once n is known (design step).
    pub observer: Option<(DMatrix<f64>, DMatrix<f64>)>,
    /// γ when given.
    pub decay_rate: Option<f64>,
    /// ε of the LMI.
    pub margin: f64,
}

/// Validated settings of the automatic design.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSettings {
    pub control_decay: f64,
    pub estimation_decay: f64,
    /// D_ζ
    pub feedthrough: DMatrix<f64>,
}

/// Parses a scenario from JSON text; errors name the path of the offending key.
pub fn parse_scenario(text: &str) -> Result<Scenario> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        CoreError::Invalid {
            field: if path == "." { "scenario".into() } else { path },
            message: describe_json_error(&inner),
        }
    })
}

fn describe_json_error(e: &serde_json::Error) -> String {
    use serde_json::error::Category;
    let what = match e.classify() {
        Category::Syntax | Category::Eof => "not valid JSON",
        Category::Io => "could not be read",
        Category::Data => "invalid value",
    };
    // serde's message already says "unknown field `X`, expected one of ..." etc.
    format!("{what}: {e}")
}

/// Builder of shape errors with the field path and what was expected.
fn shape_error(field: &str, expected: String, got: String) -> CoreError {
    CoreError::Shape {
        field: field.to_string(),
        expected,
        got,
    }
}

fn invalid(field: &str, message: impl Into<String>) -> CoreError {
    CoreError::Invalid {
        field: field.to_string(),
        message: message.into(),
    }
}

/// Shape of a JSON matrix, rejecting ragged rows and empty matrices.
fn rows_shape(field: &str, rows: &Rows) -> Result<(usize, usize)> {
    let r = rows.len();
    let c = rows.first().map_or(0, Vec::len);
    if r == 0 || c == 0 {
        return Err(invalid(
            field,
            "is empty; a matrix is a non-empty array of non-empty rows",
        ));
    }
    if let Some((i, row)) = rows.iter().enumerate().find(|(_, row)| row.len() != c) {
        return Err(invalid(
            field,
            format!(
                "row {} has {} entries, row 1 has {c}: all rows must have the same length",
                i + 1,
                row.len()
            ),
        ));
    }
    Ok((r, c))
}

/// Converts a JSON matrix after checking its shape against `(rows, cols)` (None = any) and
/// that every entry is finite. `expected` names the dimensions, e.g. "p × n_p".
pub fn matrix(
    field: &str,
    rows: &Rows,
    want: (Option<usize>, Option<usize>),
    expected: &str,
) -> Result<DMatrix<f64>> {
    let (r, c) = rows_shape(field, rows)?;
    let ok = want.0.is_none_or(|w| w == r) && want.1.is_none_or(|w| w == c);
    if !ok {
        let show = |d: Option<usize>, got: usize| d.unwrap_or(got).to_string();
        return Err(shape_error(
            field,
            format!("{}×{} ({expected})", show(want.0, r), show(want.1, c)),
            format!("{r}×{c}"),
        ));
    }
    for (i, row) in rows.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(invalid(
                    field,
                    format!(
                        "entry ({}, {}) is {v}: entries must be finite",
                        i + 1,
                        j + 1
                    ),
                ));
            }
        }
    }
    Ok(DMatrix::from_fn(r, c, |i, j| rows[i][j]))
}

/// A JSON vector of a given length with finite entries.
pub fn vector(field: &str, values: &[f64], len: usize, expected: &str) -> Result<DVector<f64>> {
    if values.len() != len {
        return Err(shape_error(
            field,
            format!("{len} entries ({expected})"),
            format!("{}", values.len()),
        ));
    }
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(invalid(
            field,
            format!("entry {} is {v}: entries must be finite", i + 1),
        ));
    }
    Ok(DVector::from_column_slice(values))
}

/// A strictly positive finite number.
pub fn positive(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            field,
            format!("must be a finite number > 0, got {v}"),
        ))
    }
}

fn at_most(field: &str, what: &str, v: usize, limit: usize) -> Result<()> {
    if v > limit {
        return Err(invalid(
            field,
            format!("{what} = {v} exceeds the limit of {limit} (docs/scenario.md, limits)"),
        ));
    }
    Ok(())
}

/// Validates the plant part (shared with a simulation's `true_plant`): returns the matrices
/// and dimensions, with `prefix` naming the object in errors.
pub fn validate_plant(prefix: &str, plant: &PlantSpec, q: usize) -> Result<(Plant, Dimensions)> {
    let field = |k: &str| format!("{prefix}.{k}");
    let (np, np2) = rows_shape(&field("A"), &plant.a)?;
    if np != np2 {
        return Err(shape_error(
            &field("A"),
            "square n_p×n_p".into(),
            format!("{np}×{np2}"),
        ));
    }
    at_most(&field("A"), "n_p", np, LIMITS.plant_states)?;
    let a = matrix(&field("A"), &plant.a, (Some(np), Some(np)), "n_p × n_p")?;
    let b = matrix(&field("B"), &plant.b, (Some(np), None), "n_p × m")?;
    let m = b.ncols();
    at_most(&field("B"), "m", m, LIMITS.inputs)?;
    let e = matrix(&field("E"), &plant.e, (Some(np), Some(q)), "n_p × q")?;
    let c = matrix(&field("C"), &plant.c, (None, Some(np)), "p × n_p")?;
    let p = c.nrows();
    at_most(&field("C"), "p", p, LIMITS.outputs)?;
    let f = matrix(&field("F"), &plant.f, (Some(p), Some(q)), "p × q")?;
    let dims = Dimensions {
        plant_states: np,
        inputs: m,
        outputs: p,
        exosystem_states: q,
    };
    Ok((Plant { a, b, e, c, f }, dims))
}

impl Scenario {
    /// Parses and validates in one step.
    pub fn from_json(text: &str) -> Result<(Scenario, Model)> {
        let s = parse_scenario(text)?;
        let model = s.validate()?;
        Ok((s, model))
    }

    pub fn to_json_pretty(&self) -> String {
        // Serializing plain data with string keys cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks every shape, value and limit; the result carries matrices of known dimensions.
    pub fn validate(&self) -> Result<Model> {
        if self.version != FORMAT_VERSION {
            return Err(invalid(
                "version",
                format!(
                    "format version {} is not supported (this build reads {FORMAT_VERSION})",
                    self.version
                ),
            ));
        }
        let (sr, sc) = rows_shape("exosystem.S", &self.exosystem.s)?;
        if sr != sc {
            return Err(shape_error(
                "exosystem.S",
                "square q×q".into(),
                format!("{sr}×{sc}"),
            ));
        }
        at_most("exosystem.S", "q", sr, LIMITS.exosystem_states)?;
        let s = matrix(
            "exosystem.S",
            &self.exosystem.s,
            (Some(sr), Some(sr)),
            "q × q",
        )?;
        let q = sr;
        let (plant, dims) = validate_plant("plant", &self.plant, q)?;
        let (np, m, p) = (dims.plant_states, dims.inputs, dims.outputs);
        let sampling_rate = positive("sampling.rate", self.sampling.rate)?;

        let internal_model = match &self.internal_model {
            None => None,
            Some(im) => {
                let (nz, nz2) = rows_shape("internal_model.G1", &im.g1)?;
                if nz != nz2 {
                    return Err(shape_error(
                        "internal_model.G1",
                        "square n_z×n_z".into(),
                        format!("{nz}×{nz2}"),
                    ));
                }
                let g1 = matrix(
                    "internal_model.G1",
                    &im.g1,
                    (Some(nz), Some(nz)),
                    "n_z × n_z",
                )?;
                let g2 = matrix("internal_model.G2", &im.g2, (Some(nz), Some(p)), "n_z × p")?;
                let k = matrix("internal_model.K", &im.k, (Some(m), Some(nz)), "m × n_z")?;
                Some((g1, g2, k))
            }
        };
        let stabilizer = match &self.stabilizer {
            None => None,
            Some(st) => {
                let (nzeta, nzeta2) = rows_shape("stabilizer.A", &st.a)?;
                if nzeta != nzeta2 {
                    return Err(shape_error(
                        "stabilizer.A",
                        "square n_ζ×n_ζ".into(),
                        format!("{nzeta}×{nzeta2}"),
                    ));
                }
                let a = matrix(
                    "stabilizer.A",
                    &st.a,
                    (Some(nzeta), Some(nzeta)),
                    "n_ζ × n_ζ",
                )?;
                let b = matrix("stabilizer.B", &st.b, (Some(nzeta), Some(m)), "n_ζ × m")?;
                let c = matrix("stabilizer.C", &st.c, (Some(m), Some(nzeta)), "m × n_ζ")?;
                let d = matrix("stabilizer.D", &st.d, (Some(m), Some(m)), "m × m")?;
                Some((a, b, c, d))
            }
        };
        if stabilizer.is_some() && internal_model.is_none() {
            return Err(invalid(
                "stabilizer",
                "a given stabilizer needs the internal model it was designed for: give internal_model too",
            ));
        }
        let spec = self.design.clone().unwrap_or_default();
        let feedthrough = match &spec.feedthrough {
            None => DMatrix::zeros(m, m),
            Some(d) => matrix("design.feedthrough", d, (Some(m), Some(m)), "m × m")?,
        };
        let design = DesignSettings {
            control_decay: positive("design.control_decay", spec.control_decay)?,
            estimation_decay: positive("design.estimation_decay", spec.estimation_decay)?,
            feedthrough,
        };
        let observer = match &self.observer {
            None => None,
            Some(o) => {
                let qm = matrix("observer.Q", &o.q, (None, Some(p)), "n × p")?;
                let wm = matrix("observer.W", &o.w, (Some(p), Some(p)), "p × p")?;
                Some((qm, wm))
            }
        };
        let (decay_rate, margin) = match &self.synthesis {
            None => (None, default_margin()),
            Some(syn) => {
                let g = syn
                    .decay_rate
                    .map(|g| positive("synthesis.decay_rate", g))
                    .transpose()?;
                if !(syn.margin.is_finite() && syn.margin >= 0.0) {
                    return Err(invalid(
                        "synthesis.margin",
                        format!("must be a finite number ≥ 0, got {}", syn.margin),
                    ));
                }
                (g, syn.margin)
            }
        };
        // The closed-loop state n = n_p + n_ζ + n_z, known here when both parts are given;
        // otherwise the design step checks it after building them.
        if let (Some((g1, ..)), Some((az, ..))) = (&internal_model, &stabilizer) {
            check_closed_loop_size(np + az.nrows() + g1.nrows())?;
        }
        Ok(Model {
            dims,
            plant,
            exosystem: s,
            sampling_rate,
            internal_model,
            stabilizer,
            design,
            observer,
            decay_rate,
            margin,
        })
    }
}

/// n = n_p + n_ζ + n_z within [`LIMITS`].
pub fn check_closed_loop_size(n: usize) -> Result<()> {
    at_most(
        "regulator",
        "n = n_p + n_ζ + n_z",
        n,
        LIMITS.closed_loop_states,
    )
}

/// A matrix as JSON rows.
pub fn rows_of(m: &DMatrix<f64>) -> Rows {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}
