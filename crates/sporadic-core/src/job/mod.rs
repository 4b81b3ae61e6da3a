//! The job layer: the only orchestration in the core. A [`Job`] is what a runner (the CLI
//! synchronously, the app's thread or Web Worker) asks for; [`run`] validates its scenario
//! with the job's overrides into one [`Model`] first, then hands the model to the job's own
//! file (one per job). The numerical modules below never import this one.
//!
//! Everything is serde, so a job and its [`Outcome`] cross a worker boundary; a
//! [`CancelToken`] stops a running job between units of work.

mod check;
mod cost;
mod optimize;
mod search;
mod simulate;
mod synthesize;
mod verify;

use serde::{Deserialize, Serialize};

pub use check::{CheckReport, DimensionsReport};
pub use optimize::{OptimizeReport, RobustnessPoint, RobustnessReport, StabilityRange, parse_kind};
pub use simulate::{FrontEndReport, SimulationReport, SimulationShare};
pub use verify::{ProcessAnswer, VerifyReport};

use crate::assumptions::check_assumptions;
use crate::cancel::CancelToken;
use crate::design::{Design, design};
use crate::error::{CoreError, Result};
use crate::progress::Progress;
use crate::scenario::{Model, Overrides, Scenario, SimulationOverrides};
use crate::sdp::{SOLVER_NAME, SOLVER_VERSION};
use crate::synthesis::{CurveReport, MaxDecayReport, MinRateReport, SynthesisReport};

/// A unit of work for a runner.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Job {
    /// Assumptions, dimensions, the regulator and its extended closed loop.
    Check { scenario: Scenario },
    /// Q, W at (λ, γ); the values given here override the scenario's.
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
        /// Also the λ at which an observer optimized for the exact rate reaches each γ.
        #[serde(default)]
        optimized: bool,
    },
    /// The best observer of the structure at λ under the scenario's (or the given) sampling
    /// process, from the LMI design (docs/math.md §12).
    Optimize {
        scenario: Scenario,
        #[serde(default)]
        sampling_rate: Option<f64>,
        #[serde(default)]
        process: Option<crate::scenario::ProcessKind>,
        #[serde(default)]
        shape: Option<f64>,
        /// ‖(Q, W)‖_F at most this (default: 10 × the start's).
        #[serde(default)]
        gain_bound: Option<f64>,
    },
    /// A fixed design's exact rate on a log grid of true mean rates, for every process kind
    /// (docs/math.md §13).
    Robustness {
        scenario: Scenario,
        rate_from: f64,
        rate_to: f64,
        points: usize,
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
            | Job::Simulate { scenario, .. }
            | Job::Optimize { scenario, .. }
            | Job::Robustness { scenario, .. } => scenario,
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
            Job::Optimize { .. } => "optimize",
            Job::Robustness { .. } => "robustness",
        }
    }

    /// What the job sets on top of its scenario.
    pub fn overrides(&self) -> Overrides {
        match self {
            Job::Synthesize {
                sampling_rate,
                decay_rate,
                ..
            } => Overrides {
                sampling_rate: *sampling_rate,
                decay_rate: *decay_rate,
                ..Default::default()
            },
            Job::MaxDecay { sampling_rate, .. } => Overrides {
                sampling_rate: *sampling_rate,
                ..Default::default()
            },
            Job::MinRate { decay_rate, .. } => Overrides {
                decay_rate: Some(*decay_rate),
                ..Default::default()
            },
            Job::Simulate { overrides, .. } => Overrides {
                simulation: overrides.clone(),
                ..Default::default()
            },
            Job::Optimize {
                sampling_rate,
                process,
                shape,
                ..
            } => Overrides {
                sampling_rate: *sampling_rate,
                simulation: SimulationOverrides {
                    process: *process,
                    shape: *shape,
                    ..Default::default()
                },
                ..Default::default()
            },
            Job::Check { .. } | Job::Curve { .. } | Job::Verify { .. } | Job::Robustness { .. } => {
                Overrides::default()
            }
        }
    }

    /// The job's scenario validated with its overrides: the model every job runs on.
    pub fn model(&self) -> Result<Model> {
        self.scenario().validate_with(&self.overrides())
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
    Optimize(Box<OptimizeReport>),
    Robustness(Box<RobustnessReport>),
}

/// The end of a job: its output or the error that stopped it (serde-able both ways).
pub type Outcome = std::result::Result<JobOutput, CoreError>;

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

/// Checks the blocking assumptions of a validated model and builds its regulator.
pub fn prepare(model: &Model) -> Result<Design> {
    check_assumptions(model)?.require()?;
    let design = design(model)?;
    if let Some((q, w)) = &model.observer {
        design.check_observer(q, w)?;
    }
    Ok(design)
}

/// The worker threads a job asked for; all cores when it did not say.
pub(crate) fn resolve_threads(threads: Option<usize>, field: &str) -> Result<usize> {
    match threads {
        None => Ok(crate::parallel::default_threads()),
        Some(0) => Err(CoreError::invalid(
            field,
            "must be ≥ 1 (leave it out to use every core)",
        )),
        Some(t) => Ok(t),
    }
}

/// Runs a job to its end. The output keeps the contract on numbers ([`crate::finite`]): one
/// that would carry a non-finite number is an internal error, never a silent `null`.
pub fn run(job: &Job, cancel: &CancelToken, progress: &mut dyn FnMut(Progress)) -> Outcome {
    cancel.check()?;
    let output = dispatch(job, cancel, progress)?;
    finite_answer(job, output)
}

/// The numbers contract (crate::finite) on a job's answer.
fn finite_answer(job: &Job, output: JobOutput) -> Outcome {
    match crate::finite::first_non_finite(&output) {
        None => Ok(output),
        Some(path) => Err(CoreError::numerical(format!(
            "the {} answer would carry a non-finite number at {path}; please report this with the scenario",
            job.name()
        ))),
    }
}

/// A curve job's request, or an error naming the job when it is not a curve.
fn curve_request(job: &Job) -> Result<(search::CurveRequest, bool)> {
    let Job::Curve {
        decay_from,
        decay_to,
        points,
        threads,
        optimized,
        ..
    } = job
    else {
        return Err(CoreError::invalid(
            "job",
            format!("a curve's points were asked of a {} job", job.name()),
        ));
    };
    Ok((
        search::CurveRequest {
            decay_from: *decay_from,
            decay_to: *decay_to,
            points: *points,
            threads: *threads,
        },
        *optimized,
    ))
}

/// A share of a `curve` job for a pool of workers: the searches of the grid points
/// `indices`, each exactly as the whole job searches it. [`assemble_curve`] of every point's
/// search gives the whole job's answer, bit for bit, however the grid was shared.
pub fn curve_points(
    job: &Job,
    indices: &[usize],
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<Vec<crate::synthesis::CurvePointSearch>> {
    let (request, _) = curve_request(job)?;
    search::curve_points(&job.model()?, &request, indices, cancel, progress)
}

/// The answer of a `curve` job from the searches of all its points (the pool's last step),
/// with the exact-optimal λ when the job asks for it.
pub fn assemble_curve(
    job: &Job,
    searches: Vec<crate::synthesis::CurvePointSearch>,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<JobOutput> {
    cancel.check()?;
    let (request, optimized) = curve_request(job)?;
    let model = job.model()?;
    let mut report = search::assemble_curve(&model, &request, searches)?;
    if optimized {
        optimize::optimize_curve(&model, &mut report, cancel, progress)?;
    }
    finite_answer(job, JobOutput::Curve(Box::new(report)))
}

/// A `simulate` job's threads, or an error naming the job when it is not a Monte-Carlo.
fn simulation_threads(job: &Job) -> Result<Option<usize>> {
    match job {
        Job::Simulate { overrides, .. } => Ok(overrides.threads),
        other => Err(CoreError::Internal(format!(
            "a {} job has no Monte-Carlo to share",
            other.name()
        ))),
    }
}

/// A `simulate` job prepared once (its design, observer, closed loops and every path's
/// sampling events) for the shares a pool worker runs and the assembly of all of them: the
/// worker that assembles keeps the plan its own share built instead of building it again.
pub struct SimulationPlan {
    job: Job,
    model: Model,
    prepared: simulate::Prepared,
}

impl SimulationPlan {
    /// Prepares a `simulate` job (the observer is synthesized here when the scenario asks).
    pub fn new(job: &Job, progress: &mut dyn FnMut(Progress)) -> Result<Self> {
        let threads = simulation_threads(job)?;
        let model = job.model()?;
        let prepared = simulate::Prepared::new(&model, threads, progress)?;
        Ok(Self {
            job: job.clone(),
            model,
            prepared,
        })
    }

    /// Whether this is the plan of `job`.
    pub fn is_for(&self, job: &Job) -> bool {
        self.job == *job
    }

    /// Share `part` of `parts`: the raw output of a contiguous range of the job's batches of
    /// paths (cut from the number of paths alone).
    pub fn share(
        &self,
        part: usize,
        parts: usize,
        cancel: &CancelToken,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<SimulationShare> {
        let run = &self.model.simulation;
        let batches = simulate::share_batches(run.paths, part, parts);
        self.prepared.run_share(run, batches, cancel, progress)
    }

    /// The job's answer from shares that cover all its batches, in any order.
    pub fn assemble(&self, shares: Vec<SimulationShare>, cancel: &CancelToken) -> Outcome {
        cancel.check()?;
        let report = self.prepared.assemble(&self.model, shares)?;
        finite_answer(&self.job, JobOutput::Simulation(Box::new(report)))
    }
}

/// Share `part` of `parts` of a `simulate` job for a pool of workers ([`SimulationPlan::share`]).
/// [`assemble_simulation`] of every part gives the whole job's answer, bit for bit.
pub fn simulation_share(
    job: &Job,
    part: usize,
    parts: usize,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<SimulationShare> {
    SimulationPlan::new(job, progress)?.share(part, parts, cancel, progress)
}

/// Path-steps below which sharing a Monte-Carlo between workers does not repay the pool's
/// set-up (each share prepares the observer and the events, and ships its e_p): measured in
/// the browser, 400 paths × 2 001 grid points ran slower on two workers than on one
/// (625 vs 391 ms), 2 000 × 2 001 ran 1.77× faster.
pub const MIN_SHARED_PATH_STEPS: usize = 1_000_000;

/// How many workers a `simulate` job is worth sharing between: its number of batches of
/// paths, or 1 when it is smaller than [`MIN_SHARED_PATH_STEPS`], is another job, or does not
/// validate (one worker then reports why).
pub fn simulation_shares(job: &Job) -> usize {
    let Job::Simulate { .. } = job else {
        return 1;
    };
    let Ok(model) = job.model() else {
        return 1;
    };
    let run = &model.simulation;
    if run.paths.saturating_mul(run.steps + 1) < MIN_SHARED_PATH_STEPS {
        return 1;
    }
    crate::engine::batch_count(run.paths)
}

/// The answer of a `simulate` job from shares that cover all its batches, in any order
/// ([`SimulationPlan::assemble`] of a plan built for it).
pub fn assemble_simulation(
    job: &Job,
    shares: Vec<SimulationShare>,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Outcome {
    cancel.check()?;
    SimulationPlan::new(job, progress)?.assemble(shares, cancel)
}

fn dispatch(job: &Job, cancel: &CancelToken, progress: &mut dyn FnMut(Progress)) -> Outcome {
    let model = job.model()?;
    match job {
        Job::Check { .. } => Ok(JobOutput::Check(Box::new(check::check(&model)?))),
        Job::Synthesize { .. } => Ok(JobOutput::Synthesis(Box::new(synthesize::run(
            &model, progress,
        )?))),
        Job::MaxDecay { .. } => Ok(JobOutput::MaxDecay(Box::new(search::max_decay(
            &model, cancel, progress,
        )?))),
        Job::MinRate { .. } => Ok(JobOutput::MinRate(Box::new(search::min_rate(
            &model, cancel,
        )?))),
        Job::Curve {
            decay_from,
            decay_to,
            points,
            threads,
            optimized,
            ..
        } => {
            let request = search::CurveRequest {
                decay_from: *decay_from,
                decay_to: *decay_to,
                points: *points,
                threads: *threads,
            };
            let mut report = search::curve(&model, &request, cancel, progress)?;
            if *optimized {
                optimize::optimize_curve(&model, &mut report, cancel, progress)?;
            }
            Ok(JobOutput::Curve(Box::new(report)))
        }
        Job::Optimize { gain_bound, .. } => Ok(JobOutput::Optimize(Box::new(optimize::optimize(
            &model,
            *gain_bound,
            cancel,
            progress,
        )?))),
        Job::Robustness {
            rate_from,
            rate_to,
            points,
            ..
        } => Ok(JobOutput::Robustness(Box::new(optimize::robustness(
            &model, *rate_from, *rate_to, *points, cancel, progress,
        )?))),
        Job::Verify { .. } => Ok(JobOutput::Verify(Box::new(verify::verify(&model)?))),
        Job::Simulate { overrides, .. } => Ok(JobOutput::Simulation(Box::new(simulate::simulate(
            &model,
            overrides.threads,
            cancel,
            progress,
        )?))),
    }
}
