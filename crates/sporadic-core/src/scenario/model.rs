//! Validation of a whole scenario, with a job's overrides, into one [`Model`]: every matrix
//! finite and of consistent shape, every rate positive, the simulation grid, initial state,
//! sampling process, noise and true plant checked, every size within [`crate::limits`]. Jobs
//! take the model and never re-validate or re-derive any of it.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::process::SamplingProcess;
use super::spec::{
    Baseline, FORMAT_VERSION, PlantSpec, ProcessKind, ProcessSpec, Rows, Scenario, default_margin,
};
use crate::error::{CoreError, Result};
use crate::limits::{
    DEFAULT_DISPLAYED_PATHS, LIMITS, MAX_DISPLAYED_PATHS, MAX_ENTRY, MAX_PATHS, MAX_STEPS,
};
use crate::rates::{DecayRate, SamplingRate};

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

/// The plant as matrices: x_p' = A x_p + B u + E w, y_p = C x_p, y_w = F w.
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

/// Validated settings of the automatic design.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSettings {
    pub control_decay: f64,
    pub estimation_decay: f64,
    /// D_ζ
    pub feedthrough: DMatrix<f64>,
}

/// What a job sets on top of the scenario (the CLI's flags, the app's knobs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// λ instead of `sampling.rate`.
    pub sampling_rate: Option<f64>,
    /// γ instead of `synthesis.decay_rate`.
    pub decay_rate: Option<f64>,
    pub simulation: SimulationOverrides,
}

/// Values that override the scenario's `simulation` object.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimulationOverrides {
    #[serde(default)]
    pub paths: Option<usize>,
    #[serde(default)]
    pub horizon: Option<f64>,
    #[serde(default)]
    pub seed: Option<u64>,
    #[serde(default)]
    pub step: Option<f64>,
    #[serde(default)]
    pub process: Option<ProcessKind>,
    #[serde(default)]
    pub shape: Option<f64>,
    #[serde(default)]
    pub baseline: Option<Baseline>,
    /// Worker threads (an execution setting: it never changes an answer).
    #[serde(default)]
    pub threads: Option<usize>,
    /// How many paths' full trajectories to return (default 5, at most the paths).
    #[serde(default)]
    pub displayed_paths: Option<usize>,
}

/// The validated `simulation` section: the Monte-Carlo and the exact trajectories run on it.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationSettings {
    pub horizon: f64,
    /// Grid step h.
    pub step: f64,
    /// horizon / step, a whole number in 1..=MAX_STEPS.
    pub steps: usize,
    pub paths: usize,
    pub seed: u64,
    /// The sampling process at the model's mean rate λ.
    pub process: SamplingProcess,
    /// Also run the zero-order-hold baseline.
    pub baseline: bool,
    /// Standard deviation of the noise on each sampled y_p.
    pub noise: f64,
    pub displayed: usize,
    /// x_p(0)
    pub x_p0: DVector<f64>,
    /// w(0)
    pub w0: DVector<f64>,
    /// The plant the simulation runs when it differs from the design model.
    pub true_plant: Option<Plant>,
}

impl SimulationSettings {
    /// The time grid t_k = k h, k = 0..=steps, ending exactly at the horizon.
    pub fn time_grid(&self) -> Vec<f64> {
        (0..=self.steps)
            .map(|k| {
                if k == self.steps {
                    self.horizon
                } else {
                    k as f64 * self.step
                }
            })
            .collect()
    }
}

/// A validated scenario with its overrides applied.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub dims: Dimensions,
    pub plant: Plant,
    /// S
    pub exosystem: DMatrix<f64>,
    /// λ (after the override).
    pub sampling_rate: SamplingRate,
    /// (G1, G2, K) when given.
    pub internal_model: Option<InternalModelMatrices>,
    /// (A_ζ, B_ζ, C_ζ, D_ζ) when given.
    pub stabilizer: Option<StabilizerMatrices>,
    pub design: DesignSettings,
    /// (Q, W) when given; their row count is checked once n is known (design step).
    pub observer: Option<(DMatrix<f64>, DMatrix<f64>)>,
    /// γ when given (after the override).
    pub decay_rate: Option<DecayRate>,
    /// ε of the LMI.
    pub margin: f64,
    pub simulation: SimulationSettings,
}

fn shape_error(field: &str, expected: String, got: String) -> CoreError {
    CoreError::Shape {
        field: field.to_string(),
        expected,
        got,
    }
}

fn invalid(field: &str, message: impl Into<String>) -> CoreError {
    CoreError::invalid(field, message)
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

/// The size of a square JSON matrix; `what` names its dimension ("n_p").
fn square_size(field: &str, rows: &Rows, what: &str) -> Result<usize> {
    let (r, c) = rows_shape(field, rows)?;
    if r != c {
        return Err(shape_error(
            field,
            format!("square {what}×{what}"),
            format!("{r}×{c}"),
        ));
    }
    Ok(r)
}

/// Converts a JSON matrix after checking its shape against `(rows, cols)` (None = any) and
/// that every entry is finite. `expected` names the dimensions, e.g. "p × n_p".
pub(crate) fn matrix(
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
            if v.abs() > MAX_ENTRY {
                return Err(invalid(
                    field,
                    format!(
                        "entry ({}, {}) is {v}: entries must be at most {MAX_ENTRY:e} in magnitude (docs/scenario.md, limits)",
                        i + 1,
                        j + 1
                    ),
                ));
            }
        }
    }
    Ok(DMatrix::from_fn(r, c, |i, j| rows[i][j]))
}

/// A JSON vector of a given length with finite entries; absent means zero.
fn vector_or_zero(
    field: &str,
    values: Option<&Vec<f64>>,
    len: usize,
    expected: &str,
) -> Result<DVector<f64>> {
    let Some(values) = values else {
        return Ok(DVector::zeros(len));
    };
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
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| v.abs() > MAX_ENTRY) {
        return Err(invalid(
            field,
            format!(
                "entry {} is {v}: entries must be at most {MAX_ENTRY:e} in magnitude",
                i + 1
            ),
        ));
    }
    Ok(DVector::from_column_slice(values))
}

/// A strictly positive finite number, at most [`MAX_ENTRY`].
pub(crate) fn positive(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 && v <= MAX_ENTRY {
        Ok(v)
    } else if v.is_finite() && v > MAX_ENTRY {
        Err(invalid(
            field,
            format!("must be at most {MAX_ENTRY:e} (docs/scenario.md, limits), got {v}"),
        ))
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

/// n = n_p + n_ζ + n_z within [`LIMITS`].
pub(crate) fn check_closed_loop_size(n: usize) -> Result<()> {
    at_most(
        "regulator",
        "n = n_p + n_ζ + n_z",
        n,
        LIMITS.closed_loop_states,
    )
}

/// Validates a plant (the scenario's, or a simulation's `true_plant`): matrices and
/// dimensions, with `prefix` naming the object in errors.
fn validate_plant(prefix: &str, plant: &PlantSpec, q: usize) -> Result<(Plant, Dimensions)> {
    let field = |k: &str| format!("{prefix}.{k}");
    let np = square_size(&field("A"), &plant.a, "n_p")?;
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
    /// Validates the scenario as it stands (no overrides).
    pub fn validate(&self) -> Result<Model> {
        self.validate_with(&Overrides::default())
    }

    /// Checks every shape, value and limit with the overrides applied; the result carries
    /// matrices of known dimensions and the validated simulation settings.
    pub fn validate_with(&self, overrides: &Overrides) -> Result<Model> {
        if self.version != FORMAT_VERSION {
            return Err(invalid(
                "version",
                format!(
                    "format version {} is not supported (this build reads {FORMAT_VERSION})",
                    self.version
                ),
            ));
        }
        let q = square_size("exosystem.S", &self.exosystem.s, "q")?;
        at_most("exosystem.S", "q", q, LIMITS.exosystem_states)?;
        let s = matrix(
            "exosystem.S",
            &self.exosystem.s,
            (Some(q), Some(q)),
            "q × q",
        )?;
        let (plant, dims) = validate_plant("plant", &self.plant, q)?;
        let (np, m, p) = (dims.plant_states, dims.inputs, dims.outputs);
        let sampling_rate = SamplingRate(positive(
            "sampling.rate",
            overrides.sampling_rate.unwrap_or(self.sampling.rate),
        )?);

        let internal_model = match &self.internal_model {
            None => None,
            Some(im) => {
                let nz = square_size("internal_model.G1", &im.g1, "n_z")?;
                // With the automatic stabilizer n_ζ = n_p + n_z: refuse a size beyond the
                // limit before any work on it.
                if self.stabilizer.is_none() {
                    at_most(
                        "internal_model.G1",
                        "n = n_p + n_ζ + n_z (automatic stabilizer: n_ζ = n_p + n_z)",
                        2 * (np + nz),
                        LIMITS.closed_loop_states,
                    )?;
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
                let nzeta = square_size("stabilizer.A", &st.a, "n_ζ")?;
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
        let (scenario_decay, margin) = match &self.synthesis {
            None => (None, default_margin()),
            Some(syn) => {
                if !(syn.margin.is_finite() && (0.0..=1.0).contains(&syn.margin)) {
                    return Err(invalid(
                        "synthesis.margin",
                        format!("must be a finite number in [0, 1], got {}", syn.margin),
                    ));
                }
                (syn.decay_rate, syn.margin)
            }
        };
        let decay_rate = overrides
            .decay_rate
            .or(scenario_decay)
            .map(|g| positive("synthesis.decay_rate", g).map(DecayRate))
            .transpose()?;
        // The closed-loop state n = n_p + n_ζ + n_z, known here when both parts are given;
        // otherwise the design step checks it after building them.
        if let (Some((g1, ..)), Some((az, ..))) = (&internal_model, &stabilizer) {
            check_closed_loop_size(np + az.nrows() + g1.nrows())?;
        }
        let simulation = self.validate_simulation(&dims, sampling_rate, &overrides.simulation)?;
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
            simulation,
        })
    }

    fn validate_simulation(
        &self,
        dims: &Dimensions,
        rate: SamplingRate,
        o: &SimulationOverrides,
    ) -> Result<SimulationSettings> {
        let spec = self.simulation.clone().unwrap_or_default();
        let horizon = positive("simulation.horizon", o.horizon.unwrap_or(spec.horizon))?;
        let step = positive("simulation.step", o.step.unwrap_or(spec.step))?;
        let steps_f = (horizon / step).round();
        if (steps_f * step - horizon).abs() > 1e-9 * horizon.max(1.0) {
            return Err(invalid(
                "simulation.horizon",
                format!("{horizon} s is not a whole number of steps of {step} s"),
            ));
        }
        if steps_f < 1.0 || steps_f > MAX_STEPS as f64 {
            return Err(invalid(
                "simulation.step",
                format!("horizon/step = {steps_f} steps; allowed 1..={MAX_STEPS}"),
            ));
        }
        let steps = steps_f as usize;
        let paths = o.paths.unwrap_or(spec.paths);
        if paths == 0 || paths > MAX_PATHS {
            return Err(invalid(
                "simulation.paths",
                format!("must be in 1..={MAX_PATHS}, got {paths}"),
            ));
        }
        let p = dims.outputs;
        // A kind given as an override brings its own shape (or none): the scenario's shape
        // belongs to the scenario's kind.
        let process_spec = ProcessSpec {
            kind: o.process.unwrap_or(spec.process.kind),
            shape: o.shape.or(
                if o.process.is_some() && o.process != Some(spec.process.kind) {
                    None
                } else {
                    spec.process.shape
                },
            ),
        };
        let process = SamplingProcess::from_spec(&process_spec, rate.get())?;
        let noise = spec.measurement_noise.unwrap_or(0.0);
        if !(noise.is_finite() && (0.0..=MAX_ENTRY).contains(&noise)) {
            return Err(invalid(
                "simulation.measurement_noise",
                format!("must be a finite number in [0, {MAX_ENTRY:e}], got {noise}"),
            ));
        }
        let displayed = match o.displayed_paths {
            None => DEFAULT_DISPLAYED_PATHS.min(paths),
            Some(k) if k <= MAX_DISPLAYED_PATHS => k.min(paths),
            Some(k) => {
                return Err(invalid(
                    "simulation.displayed_paths",
                    format!("must be at most {MAX_DISPLAYED_PATHS}, got {k}"),
                ));
            }
        };
        let (np, q) = (dims.plant_states, dims.exosystem_states);
        let init = spec.initial.as_ref();
        let x_p0 = vector_or_zero(
            "simulation.initial.x_p",
            init.and_then(|i| i.x_p.as_ref()),
            np,
            "n_p",
        )?;
        let w0 = vector_or_zero(
            "simulation.initial.w",
            init.and_then(|i| i.w.as_ref()),
            q,
            "q",
        )?;
        let true_plant = match &spec.true_plant {
            None => None,
            Some(tp) => {
                let (plant, tdims) = validate_plant("simulation.true_plant", tp, q)?;
                if tdims != *dims {
                    return Err(CoreError::Shape {
                        field: "simulation.true_plant".into(),
                        expected: format!(
                            "the dimensions of plant (n_p = {np}, m = {}, p = {p})",
                            dims.inputs
                        ),
                        got: format!(
                            "n_p = {}, m = {}, p = {}",
                            tdims.plant_states, tdims.inputs, tdims.outputs
                        ),
                    });
                }
                Some(plant)
            }
        };
        let baseline = o.baseline.unwrap_or(spec.baseline) == Baseline::Zoh;
        Ok(SimulationSettings {
            horizon,
            step,
            steps,
            paths,
            seed: o.seed.unwrap_or(spec.seed),
            process,
            baseline,
            noise,
            displayed,
            x_p0,
            w0,
            true_plant,
        })
    }
}

/// A matrix as JSON rows.
pub fn rows_of(m: &DMatrix<f64>) -> Rows {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// JSON rows as a matrix (rows of equal length, as reports write them).
pub fn matrix_of(rows: &Rows) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows.first().map_or(0, Vec::len), |i, j| {
        rows[i][j]
    })
}
