//! The job protocol: what a runner (the CLI synchronously, the app's thread or Web Worker)
//! asks the core to do, the progress it reports, and the outcome. Everything is serde so a
//! job crosses a worker boundary as JSON; a [`CancelToken`] stops a running job between units
//! of work.

use serde::{Deserialize, Serialize};

use crate::assumptions::{AssumptionReport, Check, RegulatorEquations, check_assumptions};
use crate::cancel::CancelToken;
use crate::closed_loop::{FrontEnd, closed_loop};
use crate::design::{Design, DesignReport, design};
use crate::error::{CoreError, Result};
use crate::moments::{MomentTrajectories, exact_rates, exact_trajectories};
use crate::scenario::{Model, Scenario, SimulationSpec, positive, vector};
use crate::sdp::{SOLVER_NAME, SOLVER_VERSION};
use crate::simulate::{SimulationOverrides, SimulationReport, simulate};
use crate::synthesis::{
    CurveReport, DecayGrid, MaxDecayReport, MinRateReport, Progress, SynthesisReport, curve,
    max_decay, min_rate, synthesize,
};

/// Most points a λ(γ) curve may have.
pub const MAX_CURVE_POINTS: usize = 400;

/// A unit of work for a runner.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Job {
    /// Assumptions, dimensions, the regulator and its extended closed loop.
    Check { scenario: Scenario },
    /// Q, W at (λ, γ); the flags override the scenario's values.
    Synthesize {
        scenario: Scenario,
        #[serde(default)]
        sampling_rate: Option<f64>,
        #[serde(default)]
        decay_rate: Option<f64>,
    },
    /// γ_max(λ).
    MaxDecay {
        scenario: Scenario,
        #[serde(default)]
        sampling_rate: Option<f64>,
    },
    /// λ_min(γ).
    MinRate { scenario: Scenario, decay_rate: f64 },
    /// λ_min(γ) on a uniform γ grid, ends included.
    Curve {
        scenario: Scenario,
        decay_from: f64,
        decay_to: f64,
        points: usize,
        #[serde(default)]
        threads: Option<usize>,
    },
    /// Exact verification of the scenario's `observer`.
    Verify { scenario: Scenario },
    /// Monte-Carlo of the closed loop (the scenario's observer, or one synthesized).
    Simulate {
        scenario: Scenario,
        #[serde(default)]
        overrides: SimulationOverrides,
    },
}

impl Job {
    pub fn scenario(&self) -> &Scenario {
        match self {
            Job::Check { scenario }
            | Job::Synthesize { scenario, .. }
            | Job::MaxDecay { scenario, .. }
            | Job::MinRate { scenario, .. }
            | Job::Curve { scenario, .. }
            | Job::Verify { scenario }
            | Job::Simulate { scenario, .. } => scenario,
        }
    }

    /// Short name, as the CLI's subcommand.
    pub fn name(&self) -> &'static str {
        match self {
            Job::Check { .. } => "check",
            Job::Synthesize { .. } => "synth",
            Job::MaxDecay { .. } => "max-decay",
            Job::MinRate { .. } => "min-rate",
            Job::Curve { .. } => "curve",
            Job::Verify { .. } => "verify",
            Job::Simulate { .. } => "simulate",
        }
    }
}

/// What a finished job produced.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", content = "result", rename_all = "snake_case")]
pub enum JobOutput {
    Check(Box<CheckReport>),
    Synthesis(Box<SynthesisReport>),
    MaxDecay(Box<MaxDecayReport>),
    MinRate(Box<MinRateReport>),
    Curve(Box<CurveReport>),
    Verify(Box<VerifyReport>),
    Simulation(Box<SimulationReport>),
}

/// The end of a job: its output or the error that stopped it (serde-able both ways).
pub type Outcome = std::result::Result<JobOutput, CoreError>;

/// What a runner sends back while and after running a job.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    Progress(Progress),
    Done { outcome: Outcome },
}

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

/// The CLI's `check` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CheckReport {
    pub assumptions: Vec<Check>,
    pub dimensions: DimensionsReport,
    /// −max Re eig 𝔄_c (β): > 0 iff 𝔄_c is Hurwitz.
    pub extended_closed_loop_decay: Option<f64>,
    /// max Re eig 𝔄: every observer needs λ ≥ γ + 2 · this.
    pub extended_abscissa: Option<f64>,
    pub regulator_equations: Option<RegulatorEquations>,
    pub design: Option<DesignReport>,
    /// Why the regulator could not be built, when it could not.
    pub design_error: Option<String>,
}

/// The CLI's `verify` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct VerifyReport {
    /// λ
    pub sampling_rate: f64,
    /// Exact mean-square rate of χ̃ (MATH.md §7).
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
}

/// Solver identity for answers that used it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SolverIdentity {
    pub name: String,
    pub version: String,
}

pub fn solver_identity() -> SolverIdentity {
    SolverIdentity {
        name: SOLVER_NAME.into(),
        version: SOLVER_VERSION.into(),
    }
}

/// Validates, checks the blocking assumptions and builds the regulator.
pub fn prepare(scenario: &Scenario) -> Result<(Model, Design)> {
    let model = scenario.validate()?;
    check_assumptions(&model)?.require()?;
    let design = design(&model)?;
    if let Some((q, w)) = &model.observer {
        design.check_observer(q, w)?;
    }
    Ok((model, design))
}

fn override_rate(model: &mut Model, design: &mut Design, rate: Option<f64>) -> Result<()> {
    if let Some(r) = rate {
        let r = positive("sampling.rate (--sampling-rate)", r)?;
        model.sampling_rate = r;
        design.sampling_rate = r;
    }
    Ok(())
}

fn decay_or_scenario(model: &Model, flag: Option<f64>) -> Result<f64> {
    match flag {
        Some(g) => positive("synthesis.decay_rate (--decay-rate)", g),
        None => model.decay_rate.ok_or_else(|| CoreError::Invalid {
            field: "synthesis.decay_rate".into(),
            message: "no decay rate γ: give synthesis.decay_rate in the scenario or --decay-rate"
                .into(),
        }),
    }
}

/// Runs a job to its end.
pub fn run(job: &Job, cancel: &CancelToken, progress: &mut dyn FnMut(Progress)) -> Outcome {
    cancel.check()?;
    match job {
        Job::Check { scenario } => Ok(JobOutput::Check(Box::new(check(scenario)?))),
        Job::Synthesize {
            scenario,
            sampling_rate,
            decay_rate,
        } => {
            let (mut model, mut design) = prepare(scenario)?;
            override_rate(&mut model, &mut design, *sampling_rate)?;
            let gamma = decay_or_scenario(&model, *decay_rate)?;
            progress(Progress {
                fraction: 0.0,
                message: "solving LMI (23)".into(),
            });
            let r = synthesize(&design, model.sampling_rate, gamma, model.margin)?;
            Ok(JobOutput::Synthesis(Box::new(r)))
        }
        Job::MaxDecay {
            scenario,
            sampling_rate,
        } => {
            let (mut model, mut design) = prepare(scenario)?;
            override_rate(&mut model, &mut design, *sampling_rate)?;
            let r = max_decay(&design, model.sampling_rate, model.margin, cancel, progress)?;
            Ok(JobOutput::MaxDecay(Box::new(r)))
        }
        Job::MinRate {
            scenario,
            decay_rate,
        } => {
            let (model, design) = prepare(scenario)?;
            let gamma = positive("synthesis.decay_rate (--decay-rate)", *decay_rate)?;
            let r = min_rate(&design, gamma, model.margin, cancel)?;
            Ok(JobOutput::MinRate(Box::new(r)))
        }
        Job::Curve {
            scenario,
            decay_from,
            decay_to,
            points,
            threads,
        } => {
            let (model, design) = prepare(scenario)?;
            let from = positive("--decay-from", *decay_from)?;
            let to = positive("--decay-to", *decay_to)?;
            if to < from {
                return Err(CoreError::Invalid {
                    field: "--decay-to".into(),
                    message: format!("must be ≥ --decay-from ({from}), got {to}"),
                });
            }
            if *points == 0 || *points > MAX_CURVE_POINTS {
                return Err(CoreError::Invalid {
                    field: "--points".into(),
                    message: format!("must be in 1..={MAX_CURVE_POINTS}, got {points}"),
                });
            }
            let threads = threads
                .unwrap_or_else(crate::parallel::default_threads)
                .max(1);
            let grid = DecayGrid {
                from,
                to,
                points: *points,
            };
            let r = curve(&design, grid, model.margin, threads, cancel, progress)?;
            Ok(JobOutput::Curve(Box::new(r)))
        }
        Job::Verify { scenario } => Ok(JobOutput::Verify(Box::new(verify(scenario)?))),
        Job::Simulate {
            scenario,
            overrides,
        } => Ok(JobOutput::Simulation(Box::new(simulate(
            scenario, overrides, cancel, progress,
        )?))),
    }
}

/// Everything `check` reports; only a malformed scenario is an error.
pub fn check(scenario: &Scenario) -> Result<CheckReport> {
    let model = scenario.validate()?;
    let AssumptionReport {
        checks,
        regulator_equations,
    } = check_assumptions(&model)?;
    let d = model.dims;
    let built = match checks.iter().find(|c| c.blocking && !c.holds) {
        Some(c) => Err(format!("not designed: {} fails", c.name)),
        None => design(&model).map_err(|e| e.to_string()),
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
        regulator_equations,
        design: design.as_ref().map(Design::report),
        design_error,
    })
}

/// The simulation settings of a scenario (defaults when absent), time grid checked.
pub fn simulation_grid(spec: &SimulationSpec) -> Result<(f64, usize)> {
    let h = positive("simulation.step", spec.step)?;
    let horizon = positive("simulation.horizon", spec.horizon)?;
    let steps = (horizon / h).round();
    if (steps * h - horizon).abs() > 1e-9 * horizon.max(1.0) {
        return Err(CoreError::Invalid {
            field: "simulation.horizon".into(),
            message: format!("{horizon} s is not a whole number of steps of {h} s"),
        });
    }
    Ok((h, steps as usize))
}

/// Exact verification of the scenario's observer.
pub fn verify(scenario: &Scenario) -> Result<VerifyReport> {
    let (model, design) = prepare(scenario)?;
    let Some((q, w)) = &model.observer else {
        return Err(CoreError::Invalid {
            field: "observer".into(),
            message: "verify needs a given observer {\"Q\": n×p, \"W\": p×p}".into(),
        });
    };
    let rate = model.sampling_rate;
    let exact = exact_rates(&design, q, w, rate)?;
    let best = rate - 2.0 * design.extended_abscissa;
    let verdict = if exact.mean_square_stable {
        format!(
            "mean-square stable: E‖χ̃‖² decays at rate {:.4} (the full loop at {:.4}); no observer of this structure exceeds {:.4} at λ = {rate}",
            exact.ms_decay_rate, exact.full_loop_ms_decay_rate, best
        )
    } else {
        format!(
            "NOT mean-square stable at λ = {rate}: the second moment grows at rate {:.4} (mean {})",
            -exact.full_loop_ms_decay_rate,
            if exact.full_loop_mean_decay_rate > 0.0 {
                "decays".to_string()
            } else {
                format!("grows at rate {:.4}", -exact.full_loop_mean_decay_rate)
            }
        )
    };
    let spec = scenario.simulation.clone().unwrap_or_default();
    let (h, steps) = simulation_grid(&spec)?;
    let (np, q_dim) = (model.dims.plant_states, model.dims.exosystem_states);
    let init = spec.initial.clone();
    let x_p0 = match init.as_ref().and_then(|i| i.x_p.as_ref()) {
        Some(v) => vector("simulation.initial.x_p", v, np, "n_p")?,
        None => nalgebra::DVector::zeros(np),
    };
    let w0 = match init.as_ref().and_then(|i| i.w.as_ref()) {
        Some(v) => vector("simulation.initial.w", v, q_dim, "q")?,
        None => nalgebra::DVector::zeros(q_dim),
    };
    let cl = closed_loop(&design, Some((q, w)), &design.plant, FrontEnd::Observer)?;
    let s0 = cl.initial_state(&x_p0, &w0);
    let trajectories = exact_trajectories(&design, q, w, &cl, true, &s0, h, steps)?;
    Ok(VerifyReport {
        sampling_rate: rate,
        ms_decay_rate: exact.ms_decay_rate,
        mean_decay_rate: exact.mean_decay_rate,
        full_loop_ms_decay_rate: exact.full_loop_ms_decay_rate,
        full_loop_mean_decay_rate: exact.full_loop_mean_decay_rate,
        mean_square_stable: exact.mean_square_stable,
        extended_closed_loop_decay: design.extended_closed_loop_decay,
        best_possible_ms_decay_rate: best,
        verdict,
        time: (0..=steps).map(|k| k as f64 * h).collect(),
        trajectories,
    })
}
