//! The jobs beyond the paper (docs/math.md §12, §13): `optimize` (the best observer of the
//! structure at λ under a sampling process, from the LMI design), `robustness` (a fixed
//! design's exact rate as the true mean rate and the process vary), and the exact-optimal
//! λ_min(γ) that `curve --optimized` adds to each point.

use std::time::Duration;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use web_time::Instant;

use crate::cancel::CancelToken;
use crate::design::Design;
use crate::error::{CoreError, Result};
use crate::limits::{MAX_OPTIMIZE_WORK, MAX_ROBUSTNESS_POINTS};
use crate::moments::exact_rates;
use crate::optimize::{OptimizeSettings, optimize_observer};
use crate::progress::Progress;
use crate::rates::{DecayRate, SamplingRate};
use crate::renewal::process_rates;
use crate::scenario::{Model, ProcessKind, Rows, SamplingProcess, rows_of};
use crate::synthesis::{CurveReport, synthesize_observer};

/// Rate evaluations of one optimization at most.
const MAX_EVALUATIONS: usize = 20_000;
/// Fewer than this and the search is pointless: the cost model refuses instead.
const MIN_EVALUATIONS: usize = 40;
/// Fewer gradients than this (by differences: every process but Poisson) and the search is
/// pointless too.
const MIN_GRADIENTS: usize = 4;

/// The CLI's `optimize` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct OptimizeReport {
    pub sampling_rate: f64,
    pub process: SamplingProcess,
    /// Where the search started: "given" or "LMI (23)".
    pub start: String,
    #[serde(rename = "Q")]
    pub q: Rows,
    #[serde(rename = "W")]
    pub w: Rows,
    /// The exact mean-square rate of χ̃ of the optimized design (absent: deadbeat).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ms_decay_rate: Option<f64>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub deadbeat: bool,
    /// The same rate of the start design (the LMI's, under this process).
    pub lmi_ms_decay_rate: f64,
    /// No observer of this structure does better (θ_F − 2 max Re eig 𝔄; absent for laws
    /// without an exponential tail limit: periodic, uniform).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub necessary_decay_rate: Option<f64>,
    /// The whole loop's rate (Poisson).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub full_loop_ms_decay_rate: Option<f64>,
    /// The returned design's rate recomputed from its matrices, apart from the optimizer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verified_ms_decay_rate: Option<f64>,
    pub evaluations: usize,
    pub iterations: usize,
    pub stationarity: f64,
    pub gain_bound: f64,
    pub method: String,
    /// Seconds.
    pub time: f64,
    pub notes: Vec<String>,
}

/// Work of one rate evaluation (a finite-difference gradient counts as 2 dim θ of them): an
/// eigenproblem on Sym for Poisson (≈ 10 D³, D = (n+p)(n+p+1)/2), on k copies of it for
/// Erlang, an exponential of N e^{M/λ} for periodic sampling, and a root search of about a
/// dozen Van Loan exponentials of size 2D for uniform sampling.
fn evaluation_work(design: &Design, process: &SamplingProcess) -> f64 {
    let d = (design.n + design.dims.outputs) as f64;
    let dim = d * (d + 1.0) / 2.0;
    let eig = 10.0 * dim.powi(3);
    match *process {
        SamplingProcess::Poisson { .. } => eig,
        SamplingProcess::Periodic { .. } => 40.0 * d.powi(3),
        SamplingProcess::Erlang { shape, .. } => 10.0 * (f64::from(shape) * dim).powi(3),
        SamplingProcess::Uniform { .. } => 12.0 * (25.0 * (2.0 * dim).powi(3) + eig),
        SamplingProcess::Pareto { .. } => eig,
    }
}

fn evaluations_for(design: &Design, process: &SamplingProcess, field: &str) -> Result<usize> {
    let per = evaluation_work(design, process);
    let n = (MAX_OPTIMIZE_WORK / per)
        .floor()
        .min(MAX_EVALUATIONS as f64) as usize;
    // A gradient by differences costs 2 dim θ + 1 evaluations: a search needs a few of them.
    let gradient = crate::optimize::gradient_evaluations(process, design.n, design.dims.outputs);
    if gradient > 1 && n < MIN_GRADIENTS * gradient {
        return Err(CoreError::invalid(
            field,
            format!(
                "optimizing a {}-state observer under {} sampling needs gradients by differences of {gradient} rate evaluations of about {per:.1e} operations each, so fewer than {MIN_GRADIENTS} gradients fit the limit of {MAX_OPTIMIZE_WORK:.0e} operations; use Poisson sampling (exact gradients) or a smaller model",
                design.n + design.dims.outputs,
                process.name(),
            ),
        ));
    }
    if n < MIN_EVALUATIONS {
        return Err(CoreError::invalid(
            field,
            format!(
                "optimizing a {}-state observer under {} sampling would need about {:.1e} operations per evaluation, so fewer than {MIN_EVALUATIONS} evaluations fit the limit of {MAX_OPTIMIZE_WORK:.0e}; use Poisson sampling or a smaller model",
                design.n + design.dims.outputs,
                process.name(),
                per
            ),
        ));
    }
    Ok(n)
}

/// The start of an optimization: the scenario's observer, or the LMI design at (λ, γ).
fn start_design(model: &Model, design: &Design) -> Result<(DMatrix<f64>, DMatrix<f64>, String)> {
    if let Some((q, w)) = &model.observer {
        return Ok((q.clone(), w.clone(), "given".into()));
    }
    let gamma = model.decay_rate.ok_or_else(|| {
        CoreError::invalid(
            "synthesis.decay_rate",
            "optimize starts from the LMI design at (λ, γ): give γ, or an observer {Q, W}",
        )
    })?;
    let (_, observer) = synthesize_observer(design, model.sampling_rate, gamma, model.margin)?;
    let (q, w) = observer.ok_or_else(|| {
        CoreError::Design(format!(
            "LMI (23) is infeasible at λ = {}, γ = {}: no design to start from; lower γ or give an observer",
            model.sampling_rate, gamma
        ))
    })?;
    Ok((q, w, "LMI (23)".into()))
}

/// The tail limit θ_F − 2 sa(𝔄) (docs/math.md 7b.4): no design exceeds it.
fn necessary(design: &Design, process: &SamplingProcess) -> Option<f64> {
    let sa = design.extended_abscissa;
    match *process {
        SamplingProcess::Poisson { rate } => Some(rate - 2.0 * sa),
        SamplingProcess::Erlang { rate, shape } => Some(f64::from(shape) * rate - 2.0 * sa),
        SamplingProcess::Pareto { .. } => Some(-2.0 * sa),
        SamplingProcess::Periodic { .. } | SamplingProcess::Uniform { .. } => None,
    }
}

pub(super) fn optimize(
    model: &Model,
    gain_bound: Option<f64>,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<OptimizeReport> {
    let started = Instant::now();
    let design = super::prepare(model)?;
    let process = model.simulation.process;
    if matches!(process, SamplingProcess::Pareto { .. }) {
        return Err(CoreError::invalid(
            "simulation.process",
            "under Pareto intervals no observer of this structure decays exponentially in mean square (docs/math.md 7b.8): there is no rate to optimize",
        ));
    }
    let evaluations = evaluations_for(&design, &process, "simulation.process")?;
    let (q0, w0, start) = start_design(model, &design)?;
    let settings = OptimizeSettings {
        process,
        gain_bound,
        restarts: 3,
        max_evaluations: evaluations,
        seed: 1,
    };
    let out = optimize_observer(&design, &q0, &w0, &settings, cancel, progress)?;
    let again = process_rates(&design, &out.q, &out.w, &process)?;
    let full = match process {
        SamplingProcess::Poisson { rate } => {
            Some(exact_rates(&design, &out.q, &out.w, SamplingRate(rate))?.full_loop_ms_decay_rate)
        }
        _ => None,
    };
    let mut notes = Vec::new();
    if out.deadbeat {
        notes.push("Deadbeat: the sample-to-sample map of χ̃ is (numerically) nilpotent, so the estimation error vanishes after a few samples (docs/math.md 7b.9). Such gains amplify measurement noise; the gain bound keeps them finite.".into());
    }
    if !matches!(process, SamplingProcess::Poisson { .. }) {
        notes.push(format!(
            "LMI (23) certifies Poisson sampling only: its design is the start, and {} sampling is where the exact rate is the only guide.",
            process.name()
        ));
    }
    if let (Some(c), Some(r)) = (necessary(&design, &process), out.rate)
        && c - r < 1e-6 * (1.0 + c.abs())
    {
        notes.push(
            "The optimized rate reaches the bound no observer of this structure exceeds.".into(),
        );
    }
    Ok(OptimizeReport {
        sampling_rate: process.rate(),
        process,
        start,
        q: rows_of(&out.q),
        w: rows_of(&out.w),
        ms_decay_rate: out.rate,
        deadbeat: out.deadbeat,
        lmi_ms_decay_rate: out.start_rate,
        necessary_decay_rate: necessary(&design, &process),
        full_loop_ms_decay_rate: full,
        verified_ms_decay_rate: again.ms_decay_rate,
        evaluations: out.evaluations,
        iterations: out.iterations,
        stationarity: out.stationarity,
        gain_bound: out.gain_bound,
        method: out.method,
        time: started.elapsed().as_secs_f64(),
        notes,
    })
}

/// One (λ, process) of a robustness study.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RobustnessPoint {
    pub sampling_rate: f64,
    pub process: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ms_decay_rate: Option<f64>,
    pub mean_square_stable: bool,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub deadbeat: bool,
    pub verdict: String,
}

/// Where each process keeps the design stable on the grid.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StabilityRange {
    pub process: String,
    /// The smallest and largest grid rates at which it is mean-square stable (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stable_from: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stable_to: Option<f64>,
    /// Stability is lost and regained within the grid (the rate is not monotone in λ).
    pub interrupted: bool,
}

/// The CLI's `robustness` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RobustnessReport {
    /// The design's own λ.
    pub design_sampling_rate: f64,
    /// "given" or "synthesized".
    pub observer_source: String,
    #[serde(rename = "Q")]
    pub q: Rows,
    #[serde(rename = "W")]
    pub w: Rows,
    pub rates: Vec<f64>,
    pub points: Vec<RobustnessPoint>,
    pub ranges: Vec<StabilityRange>,
}

impl RobustnessReport {
    /// One row per (rate, process): `sampling_rate,process,ms_decay_rate,mean_square_stable`.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("sampling_rate,process,ms_decay_rate,mean_square_stable\n");
        for p in &self.points {
            out.push_str(&format!(
                "{},{},{},{}\n",
                p.sampling_rate,
                p.process.replace(',', ";"),
                p.ms_decay_rate.map_or(String::new(), |r| r.to_string()),
                p.mean_square_stable
            ));
        }
        out
    }
}

/// The processes of a robustness study, each at mean rate λ: the scenario's shape where it
/// has one of that kind.
fn processes_at(model: &Model, rate: f64) -> Vec<SamplingProcess> {
    let (erlang_k, pareto_alpha) = match model.simulation.process {
        SamplingProcess::Erlang { shape, .. } => (shape, 2.5),
        SamplingProcess::Pareto { shape, .. } => (3, shape),
        _ => (3, 2.5),
    };
    vec![
        SamplingProcess::Poisson { rate },
        SamplingProcess::Periodic { rate },
        SamplingProcess::Erlang {
            rate,
            shape: erlang_k,
        },
        SamplingProcess::Uniform { rate },
        SamplingProcess::Pareto {
            rate,
            shape: pareto_alpha,
        },
    ]
}

pub(super) fn robustness(
    model: &Model,
    rate_from: f64,
    rate_to: f64,
    points: usize,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<RobustnessReport> {
    for (field, v) in [("rate_from", rate_from), ("rate_to", rate_to)] {
        if !(v.is_finite() && v > 0.0 && v <= crate::limits::MAX_ENTRY) {
            return Err(CoreError::invalid(
                field,
                format!(
                    "a sampling rate must be in (0, {:e}], got {v}",
                    crate::limits::MAX_ENTRY
                ),
            ));
        }
    }
    if rate_to < rate_from {
        return Err(CoreError::invalid("rate_to", "must be at least rate_from"));
    }
    if !(1..=MAX_ROBUSTNESS_POINTS).contains(&points) {
        return Err(CoreError::invalid(
            "points",
            format!("must be in 1..={MAX_ROBUSTNESS_POINTS}, got {points}"),
        ));
    }
    let design = super::prepare(model)?;
    let work =
        points as f64 * (evaluation_work(&design, &SamplingProcess::Poisson { rate: 1.0 }) * 70.0);
    if work > MAX_OPTIMIZE_WORK {
        return Err(CoreError::invalid(
            "points",
            format!(
                "{points} rates × 5 processes of a {}-state observer need about {work:.1e} operations, beyond the limit of {MAX_OPTIMIZE_WORK:.0e}; use fewer points",
                design.n + design.dims.outputs
            ),
        ));
    }
    let (q, w, source) = match &model.observer {
        Some((q, w)) => (q.clone(), w.clone(), "given"),
        None => {
            let (q, w, _) = start_design(model, &design)?;
            (q, w, "synthesized")
        }
    };
    let rates: Vec<f64> = (0..points)
        .map(|i| {
            if points == 1 {
                rate_from
            } else {
                let t = i as f64 / (points - 1) as f64;
                (rate_from.ln() + t * (rate_to.ln() - rate_from.ln())).exp()
            }
        })
        .collect();
    let mut out = Vec::with_capacity(points * 5);
    for (i, &rate) in rates.iter().enumerate() {
        cancel.check()?;
        progress(Progress::new(
            i as f64 / points as f64,
            format!("exact rates at λ = {rate:.4}"),
        ));
        for process in processes_at(model, rate) {
            let r = process_rates(&design, &q, &w, &process)?;
            out.push(RobustnessPoint {
                sampling_rate: rate,
                process: kind_name(&process).into(),
                ms_decay_rate: r.ms_decay_rate,
                mean_square_stable: r.mean_square_stable,
                deadbeat: r.deadbeat,
                verdict: r.verdict,
            });
        }
    }
    let ranges = ["poisson", "periodic", "erlang", "uniform", "pareto"]
        .iter()
        .map(|kind| {
            let stable: Vec<bool> = out
                .iter()
                .filter(|p| p.process == *kind)
                .map(|p| p.mean_square_stable)
                .collect();
            let first = stable.iter().position(|s| *s);
            let last = stable.iter().rposition(|s| *s);
            StabilityRange {
                process: (*kind).into(),
                stable_from: first.map(|i| rates[i]),
                stable_to: last.map(|i| rates[i]),
                interrupted: match (first, last) {
                    (Some(a), Some(b)) => stable[a..=b].iter().any(|s| !s),
                    _ => false,
                },
            }
        })
        .collect();
    Ok(RobustnessReport {
        design_sampling_rate: model.sampling_rate.get(),
        observer_source: source.into(),
        q: rows_of(&q),
        w: rows_of(&w),
        rates,
        points: out,
        ranges,
    })
}

fn kind_name(p: &SamplingProcess) -> &'static str {
    match p {
        SamplingProcess::Poisson { .. } => "poisson",
        SamplingProcess::Periodic { .. } => "periodic",
        SamplingProcess::Erlang { .. } => "erlang",
        SamplingProcess::Uniform { .. } => "uniform",
        SamplingProcess::Pareto { .. } => "pareto",
    }
}

/// `curve --optimized`: for each point with an LMI λ_min, the smallest λ at which an
/// optimized observer (exact rate, Poisson) reaches γ, by bisection on λ between the bound
/// γ + 2 sa(𝔄) and the LMI's λ_min, warm-started from the LMI design. The bisection
/// assumes that the optimal rate grows with λ, which is not proven (docs/math.md §12, §13):
/// the answer is a λ at which the optimizer reaches γ, an upper estimate of λ_exact(γ).
pub(super) fn optimize_curve(
    model: &Model,
    report: &mut CurveReport,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<()> {
    let design = super::prepare(model)?;
    let per_point = evaluations_for(
        &design,
        &SamplingProcess::Poisson { rate: 1.0 },
        "optimized",
    )?
    .min(MAX_EVALUATIONS);
    // A share of the budget per bisection step.
    let steps = 10;
    let budget = (per_point / 10).clamp(MIN_EVALUATIONS, 120);
    let total = report.points.len();
    // A bound on the whole extension whatever the model (the cost model above is per point).
    let deadline = Instant::now() + Duration::from_secs(120);
    for (i, point) in report.points.iter_mut().enumerate() {
        cancel.check()?;
        progress(Progress::new(
            i as f64 / total.max(1) as f64,
            format!("exact-optimal λ for γ = {:.4}", point.decay_rate),
        ));
        let Some(lmi_rate) = point.sampling_rate_min else {
            continue;
        };
        let gamma = point.decay_rate;
        // The search's certified point, re-solved (a hair above it when the solver needs it).
        let mut start = None;
        for factor in [1.0, 1.0 + 1e-6, 1.0 + 1e-4, 1.0 + 1e-2] {
            let (_, observer) = synthesize_observer(
                &design,
                SamplingRate(lmi_rate * factor),
                DecayRate(gamma),
                model.margin,
            )?;
            if observer.is_some() {
                start = observer;
                break;
            }
        }
        let Some((mut q, mut w)) = start else {
            continue;
        };
        let (mut lo, mut hi) = (point.necessary_sampling_rate.max(0.0), lmi_rate);
        for _ in 0..steps {
            if Instant::now() > deadline || (hi - lo) <= 5e-4 * hi {
                break;
            }
            cancel.check()?;
            let mid = 0.5 * (lo + hi);
            let settings = OptimizeSettings {
                process: SamplingProcess::Poisson { rate: mid },
                gain_bound: None,
                restarts: 0,
                max_evaluations: budget,
                seed: 1,
            };
            let out = optimize_observer(&design, &q, &w, &settings, cancel, &mut |_| {})?;
            if out.rate.is_some_and(|r| r >= gamma) {
                hi = mid;
                q = out.q;
                w = out.w;
            } else {
                lo = mid;
            }
        }
        // hi is a λ at which some design reaches γ: the LMI's, or one the optimizer found.
        point.sampling_rate_min_optimized = Some(hi);
    }
    Ok(())
}

/// The kind of a process (for the CLI's flags).
pub fn parse_kind(name: &str) -> Option<ProcessKind> {
    Some(match name {
        "poisson" => ProcessKind::Poisson,
        "periodic" => ProcessKind::Periodic,
        "erlang" => ProcessKind::Erlang,
        "uniform" => ProcessKind::Uniform,
        "pareto" => ProcessKind::Pareto,
        _ => return None,
    })
}
