//! The `simulate` job: the Monte-Carlo of the closed loop (the scenario's observer, or one
//! synthesized and certified at its (λ, γ)), optionally the zero-order-hold baseline on the
//! very same sampling sequences, with the exact moments beside the estimates.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::cancel::CancelToken;
use crate::closed_loop::{ClosedLoop, FrontEnd, closed_loop};
use crate::design::Design;
use crate::engine::statistics::{
    GapHistogram, PathStatistics, first_non_finite, first_non_finite_row, gap_histogram,
};
use crate::engine::{
    DisplayedPath, EngineRequest, EngineShare, EngineSummary, batch_count, merge_shares,
    run_engine_share, run_engine_streaming,
};
use crate::error::{CoreError, Result};
use crate::moments::{exact_mean_e_p, exact_rates, exact_second_moments};
use crate::progress::Progress;
use crate::rates::{DecayRate, SamplingRate};
use crate::sampling::{PathEvents, SamplingProcess, draw_events};
use crate::scenario::{Model, Rows, SimulationSettings, rows_of};
use crate::synthesis::synthesize_observer;

/// Statistics of one front end (the observer, or the zero-order-hold baseline).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FrontEndReport {
    pub front_end: String,
    #[serde(flatten)]
    pub statistics: PathStatistics,
    /// Exact E[e_p(t)] (Poisson sampling only; also with a true plant that differs from the
    /// design model, since the mean obeys a linear ODE).
    pub exact_mean_e_p: Option<Vec<Vec<f64>>>,
    pub displayed: Vec<DisplayedPath>,
    /// The first grid time at which a number of this front end stopped being finite (the
    /// loop diverged, or overflowed): every array of this front end ends just before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged_at: Option<f64>,
}

impl FrontEndReport {
    /// The first grid index with a non-finite value in this front end's arrays.
    fn first_non_finite(&self, time: &[f64]) -> usize {
        let exact = self
            .exact_mean_e_p
            .as_deref()
            .map_or(usize::MAX, first_non_finite_row);
        self.displayed
            .iter()
            .map(|d| d.first_non_finite(time))
            .chain([self.statistics.first_non_finite(), exact])
            .min()
            .unwrap_or(usize::MAX)
    }

    /// Ends every array at grid index `len` (exclusive), recording where it diverged.
    fn truncate(&mut self, len: usize, time: &[f64]) {
        if len >= time.len() {
            return;
        }
        self.diverged_at = Some(time[len]);
        self.statistics.truncate(len);
        if let Some(e) = self.exact_mean_e_p.as_mut() {
            e.truncate(len);
        }
        for d in &mut self.displayed {
            d.truncate(len, time);
        }
    }
}

/// The CLI's `simulate` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SimulationReport {
    pub time: Vec<f64>,
    #[serde(flatten)]
    pub observer: FrontEndReport,
    /// Monte-Carlo E‖χ̃(t)‖².
    pub ms_chi_tilde_mc: Option<Vec<f64>>,
    /// Exact E‖χ̃(t)‖² (docs/math.md §7), Poisson sampling and matching plant only.
    pub ms_chi_tilde_exact: Option<Vec<f64>>,
    /// Monte-Carlo and exact E‖x̃(t)‖², x̃ = (x̃_α, χ̃).
    pub ms_x_tilde_mc: Option<Vec<f64>>,
    pub ms_x_tilde_exact: Option<Vec<f64>>,
    /// The LMI certificate cond(P) e^{−γt} ‖χ̃(0)‖² [eq:27a] (for a synthesized observer).
    pub certificate_bound: Option<Vec<f64>>,
    /// The observer's divergence (see [`FrontEndReport::diverged_at`]): `time` and every
    /// top-level array end just before it; the last time kept is `last_finite_time`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last_finite_time: Option<f64>,
    /// Sample instants of the first path.
    pub sample_times: Vec<f64>,
    /// Longest inter-sample gap over all paths.
    pub max_gap: f64,
    pub gap_histogram: GapHistogram,
    pub paths: usize,
    pub seed: u64,
    pub step: f64,
    pub horizon: f64,
    pub process: SamplingProcess,
    pub outside_theory: bool,
    pub measurement_noise: f64,
    pub model_mismatch: bool,
    /// Where (Q, W) came from: "given" or "synthesized".
    pub observer_source: String,
    #[serde(rename = "Q")]
    pub q: Rows,
    #[serde(rename = "W")]
    pub w: Rows,
    /// Exact mean-square rate of the observer used (Poisson at λ).
    pub ms_decay_rate: f64,
    pub baseline: Option<FrontEndReport>,
    pub notes: Vec<String>,
    /// Exact E‖e_p(t)‖² with the measurement noise (docs/math.md §11): Poisson sampling, the
    /// design model as the plant, within the cost limit of the full state's moment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact_ms_e_p: Option<Vec<f64>>,
    /// lim E‖e_p(t)‖², exact, when the full loop is mean-square stable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stationary_ms_e_p: Option<f64>,
    /// κ = lim E‖e_p‖² / σ²: what each unit of noise variance costs (noise only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_gain: Option<f64>,
    #[serde(flatten)]
    pub under_process: super::verify::ProcessAnswer,
}

/// Keeps the rows `keep` of a per-time series.
fn pick<T: Clone>(series: &mut Vec<T>, keep: &[usize]) {
    *series = keep
        .iter()
        .filter_map(|&k| series.get(k).cloned())
        .collect();
}

impl FrontEndReport {
    fn thin(&mut self, keep: &[usize]) {
        let st = &mut self.statistics;
        pick(&mut st.mean_e_p, keep);
        if let Some(s) = st.stderr_e_p.as_mut() {
            pick(s, keep);
        }
        pick(&mut st.quantiles.p05, keep);
        pick(&mut st.quantiles.p50, keep);
        pick(&mut st.quantiles.p95, keep);
        pick(&mut st.ms_e_p, keep);
        if let Some(s) = st.ms_e_p_stderr.as_mut() {
            pick(s, keep);
        }
        if let Some(e) = self.exact_mean_e_p.as_mut() {
            pick(e, keep);
        }
        for d in &mut self.displayed {
            for series in [
                &mut d.e_p,
                &mut d.e_p_hat,
                &mut d.y_p,
                &mut d.y_w,
                &mut d.u,
                &mut d.x_p,
            ] {
                pick(series, keep);
            }
        }
    }
}

impl SimulationReport {
    /// The same answer on at most `points + 1` grid times (every k-th time, the last one
    /// always): what a plot of that width can draw. Samples, jumps and statistics of gaps are
    /// kept whole; every value kept is the exact one at its time.
    pub fn thinned(&self, points: usize) -> SimulationReport {
        let n = self.time.len();
        let mut out = self.clone();
        let points = points.max(2);
        if n <= points + 1 {
            return out;
        }
        let k = (n - 1).div_ceil(points);
        let mut keep: Vec<usize> = (0..n).step_by(k).collect();
        if keep.last() != Some(&(n - 1)) {
            keep.push(n - 1);
        }
        pick(&mut out.time, &keep);
        out.observer.thin(&keep);
        if let Some(b) = out.baseline.as_mut() {
            b.thin(&keep);
        }
        for series in [
            &mut out.ms_chi_tilde_mc,
            &mut out.ms_chi_tilde_exact,
            &mut out.ms_x_tilde_mc,
            &mut out.ms_x_tilde_exact,
            &mut out.certificate_bound,
            &mut out.exact_ms_e_p,
        ]
        .into_iter()
        .flatten()
        {
            pick(series, &keep);
        }
        out
    }

    /// The answer as CSV (docs/scenario.md): one row per grid time, `time`, then for each
    /// component i `mean_e_p_i, exact_mean_e_p_i, p05_i, p50_i, p95_i` (an empty exact cell
    /// outside the theory).
    pub fn to_csv(&self) -> String {
        let stats = &self.observer.statistics;
        let p = stats.mean_e_p.first().map_or(0, Vec::len);
        let mut out = String::from("time");
        for i in 0..p {
            for c in ["mean_e_p", "exact_mean_e_p", "p05", "p50", "p95"] {
                out.push_str(&format!(",{c}_{i}"));
            }
        }
        out.push('\n');
        for (k, t) in self.time.iter().enumerate() {
            out.push_str(&format!("{t}"));
            for i in 0..p {
                let exact = self
                    .observer
                    .exact_mean_e_p
                    .as_ref()
                    .map_or(String::new(), |e| e[k][i].to_string());
                let q = &stats.quantiles;
                out.push_str(&format!(
                    ",{},{exact},{},{},{}",
                    stats.mean_e_p[k][i], q.p05[k][i], q.p50[k][i], q.p95[k][i]
                ));
            }
            out.push('\n');
        }
        out
    }
}

/// Exact E[e_p] on the run's grid when the process is the theory's (Poisson).
fn exact_mean_if_poisson(
    cl: &ClosedLoop,
    rate: SamplingRate,
    theory: bool,
    s0: &DVector<f64>,
    step: f64,
    steps: usize,
) -> Result<Option<Vec<Vec<f64>>>> {
    if theory {
        exact_mean_e_p(cl, rate, s0, step, steps).map(Some)
    } else {
        Ok(None)
    }
}

/// What a Monte-Carlo needs before its paths run, the same in every worker that shares it:
/// the design, the observer (given, or synthesized and certified), the closed loops, the
/// sampling events of every path.
pub(super) struct Prepared {
    design: Design,
    moment_plan: Option<super::cost::MomentPlan>,
    q: DMatrix<f64>,
    w: DMatrix<f64>,
    source: &'static str,
    certificate: Option<(f64, DecayRate)>,
    mismatch: bool,
    cl: ClosedLoop,
    s0: DVector<f64>,
    /// The zero-order-hold loop and its initial state, when the baseline is asked for.
    zoh: Option<(ClosedLoop, DVector<f64>)>,
    events: Vec<PathEvents>,
    threads: usize,
}

impl Prepared {
    pub(super) fn new(
        model: &Model,
        threads: Option<usize>,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Self> {
        let threads = super::resolve_threads(threads, "threads")?;
        let design = super::prepare(model)?;
        let limits = super::cost::simulation(model, &design)?;
        let run = &model.simulation;
        let exact_second = run.process.is_theory() && run.true_plant.is_none();
        let moment_plan = if exact_second {
            Some(super::cost::exact_moments(model, &design)?)
        } else {
            None
        };
        let p = model.dims.outputs;
        let (q, w, source, certificate) = observer_for(model, &design, progress)?;
        let plant = run
            .true_plant
            .clone()
            .unwrap_or_else(|| design.plant.clone());
        let mismatch = run.true_plant.is_some();
        let cl = closed_loop(&design, Some((&q, &w)), &plant, FrontEnd::Observer)?;
        let s0 = cl.initial_state(&run.x_p0, &run.w0);
        // The stiffness check of the event tables runs before any sample is drawn.
        crate::engine::check_step(&cl, run.step)?;
        let zoh = if run.baseline {
            let zoh = closed_loop(&design, None, &plant, FrontEnd::ZeroOrderHold)?;
            let z0 = zoh.initial_state(&run.x_p0, &run.w0);
            Some((zoh, z0))
        } else {
            None
        };
        let events = draw_events(
            &run.process,
            run.horizon,
            run.noise,
            p,
            run.paths,
            run.seed,
            &limits,
        )
        .map_err(|cap| super::cost::event_cap_error(cap, &run.process))?;
        Ok(Self {
            design,
            moment_plan,
            q,
            w,
            source,
            certificate,
            mismatch,
            cl,
            s0,
            zoh,
            events,
            threads,
        })
    }

    /// The engine's request for the observer's loop.
    fn observer_request<'a>(&'a self, run: &SimulationSettings) -> EngineRequest<'a> {
        let mut squared_norms = Vec::new();
        if let (Some(tchi), Some(talpha)) = (&self.cl.chi_tilde, &self.cl.x_alpha_tilde) {
            squared_norms.push(("chi_tilde", tchi.clone()));
            squared_norms.push(("x_alpha_tilde", talpha.clone()));
        }
        self.request(run, &self.cl, &self.s0, squared_norms)
    }

    /// The engine's request for the zero-order-hold baseline, on the very same events.
    fn baseline_request<'a>(&'a self, run: &SimulationSettings) -> Option<EngineRequest<'a>> {
        let (zoh, z0) = self.zoh.as_ref()?;
        Some(self.request(run, zoh, z0, Vec::new()))
    }

    fn request<'a>(
        &'a self,
        run: &SimulationSettings,
        closed_loop: &'a ClosedLoop,
        initial_state: &DVector<f64>,
        squared_norms: Vec<(&'static str, DMatrix<f64>)>,
    ) -> EngineRequest<'a> {
        EngineRequest {
            closed_loop,
            initial_state: initial_state.clone(),
            horizon: run.horizon,
            step: run.step,
            steps: run.steps,
            paths: run.paths,
            events: &self.events,
            displayed: run.displayed,
            squared_norms,
        }
    }
}

/// A worker's share of a Monte-Carlo (a pool in the browser): the raw output of some of its
/// batches of paths, for the observer and the baseline. [`assemble`] of shares that cover every
/// batch is the whole job's answer, bit for bit, however the batches were shared.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SimulationShare {
    pub observer: EngineShare,
    pub baseline: Option<EngineShare>,
}

/// The batches share `part` of `parts` runs: contiguous, cut from the batch count alone.
pub(super) fn share_batches(paths: usize, part: usize, parts: usize) -> std::ops::Range<usize> {
    let batches = batch_count(paths);
    let parts = parts.max(1);
    batches * part / parts..batches * (part + 1) / parts
}

impl Prepared {
    /// Runs the batches `batches` of the observer's loop and of the baseline's.
    pub(super) fn run_share(
        &self,
        run: &SimulationSettings,
        batches: std::ops::Range<usize>,
        cancel: &CancelToken,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<SimulationShare> {
        let share = |req: &EngineRequest<'_>, label, progress: &mut dyn FnMut(Progress)| {
            run_engine_share(req, batches.clone(), self.threads, cancel, progress, label)
        };
        let observer = share(&self.observer_request(run), "hybrid observer", progress)?;
        let baseline = match self.baseline_request(run) {
            Some(req) => Some(share(&req, "zero-order hold", progress)?),
            None => None,
        };
        Ok(SimulationShare { observer, baseline })
    }

    /// The report from shares that cover every batch: merged in batch order, then finished.
    pub(super) fn assemble(
        &self,
        model: &Model,
        shares: Vec<SimulationShare>,
    ) -> Result<SimulationReport> {
        let run = &model.simulation;
        let (observer, baseline): (Vec<_>, Vec<_>) =
            shares.into_iter().map(|s| (s.observer, s.baseline)).unzip();
        let observed = merge_shares(&self.observer_request(run), observer)?;
        let baseline = match self.baseline_request(run) {
            Some(req) => {
                let shares = baseline
                    .into_iter()
                    .collect::<Option<Vec<_>>>()
                    .ok_or_else(|| {
                        CoreError::Internal("a share of the Monte-Carlo has no baseline".into())
                    })?;
                Some(EngineSummary::of(merge_shares(&req, shares)?))
            }
            None => None,
        };
        finish(model, self, EngineSummary::of(observed), baseline)
    }
}

/// Runs the Monte-Carlo of a validated model on `threads` threads (all cores when None), its
/// statistics computed as the engine goes: the answer of [`simulate_share`] and [`assemble`]
/// over every batch, bit for bit (tested), without every path's e_p in memory.
pub(super) fn simulate(
    model: &Model,
    threads: Option<usize>,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<SimulationReport> {
    let run = &model.simulation;
    let prepared = Prepared::new(model, threads, progress)?;
    let threads = prepared.threads;
    let observed = run_engine_streaming(
        &prepared.observer_request(run),
        threads,
        cancel,
        progress,
        "hybrid observer",
    )?;
    let baseline = match prepared.baseline_request(run) {
        Some(req) => Some(run_engine_streaming(
            &req,
            threads,
            cancel,
            progress,
            "zero-order hold",
        )?),
        None => None,
    };
    finish(model, &prepared, observed, baseline)
}

/// Statistics, exact moments, divergence and notes of a run whose paths have run.
fn finish(
    model: &Model,
    prepared: &Prepared,
    observed: EngineSummary,
    baseline_output: Option<EngineSummary>,
) -> Result<SimulationReport> {
    let run = &model.simulation;
    let Prepared {
        design,
        moment_plan,
        q,
        w,
        source,
        certificate,
        mismatch,
        cl,
        s0,
        zoh,
        events,
        threads: _,
    } = prepared;
    let (design, q, w, cl, s0, mismatch, certificate) =
        (design, q, w, cl, s0, *mismatch, *certificate);
    let rate = model.sampling_rate;
    let p = model.dims.outputs;
    let theory = run.process.is_theory();
    let n = run.paths as f64;
    let mc = |k: usize| {
        observed
            .squared_norm_sums
            .get(k)
            .map(|v| v.iter().map(|x| x / n).collect::<Vec<f64>>())
    };
    let mut ms_chi_tilde_mc = mc(0);
    // ‖x̃‖² = ‖x̃_α‖² + ‖χ̃‖².
    let mut ms_x_tilde_mc = match (mc(0), mc(1)) {
        (Some(c), Some(a)) => Some(c.iter().zip(&a).map(|(x, y)| x + y).collect()),
        _ => None,
    };
    let mut moment_note = None;
    let (mut ms_chi_tilde_exact, mut ms_x_tilde_exact) = if let Some(plan) = &moment_plan {
        moment_note = plan.note.clone();
        exact_second_moments(
            design,
            q,
            w,
            rate,
            cl,
            s0,
            run.step,
            run.steps,
            plan.full_state,
        )?
        .map_or((None, None), |(c, f)| (Some(c), f))
    } else {
        (None, None)
    };
    // E‖e_p‖² exactly, with the noise, where the full state's moment is affordable (with
    // no noise, ms_x_tilde_exact already says how the loop converges).
    let noise = match (&moment_plan, &cl.chi_tilde, &cl.x_alpha_tilde) {
        (Some(plan), Some(tchi), Some(talpha)) if plan.full_state && run.noise > 0.0 => {
            let n_ext = design.n;
            let mut x0 = nalgebra::DVector::zeros(2 * n_ext + p);
            x0.rows_mut(0, n_ext).copy_from(&(talpha * s0));
            x0.rows_mut(n_ext, n_ext + p).copy_from(&(tchi * s0));
            Some(crate::moments::noise_moments(
                design, q, w, rate, run.noise, &x0, run.step, run.steps,
            )?)
        }
        _ => None,
    };
    let (mut exact_ms_e_p, stationary_ms_e_p) = match noise {
        Some(m) => (Some(m.ms_e_p), m.stationary_ms_e_p),
        None => (None, None),
    };
    let time = run.time_grid();
    let mut certificate_bound = match (certificate, &cl.chi_tilde, theory && !mismatch) {
        (Some((cond, gamma)), Some(tchi), true) => {
            let chi0 = (tchi * s0).norm_squared();
            Some(
                time.iter()
                    .map(|t| cond * (-gamma.get() * t).exp() * chi0)
                    .collect(),
            )
        }
        _ => None,
    };
    let observer = FrontEndReport {
        front_end: "hybrid observer".into(),
        statistics: observed.statistics,
        exact_mean_e_p: exact_mean_if_poisson(cl, rate, theory, s0, run.step, run.steps)?,
        displayed: observed.displayed,
        diverged_at: None,
    };
    let baseline = match (zoh, baseline_output) {
        (Some((zoh, z0)), Some(out)) => Some(FrontEndReport {
            front_end: "zero-order hold".into(),
            statistics: out.statistics,
            exact_mean_e_p: exact_mean_if_poisson(zoh, rate, theory, z0, run.step, run.steps)?,
            displayed: out.displayed,
            diverged_at: None,
        }),
        _ => None,
    };
    let mut observer = observer;
    let mut baseline = baseline;
    let (time, last_finite_time) = end_at_first_non_finite(
        time,
        &run.time_grid(),
        &mut observer,
        baseline.as_mut(),
        [
            &mut ms_chi_tilde_mc,
            &mut ms_chi_tilde_exact,
            &mut ms_x_tilde_mc,
            &mut ms_x_tilde_exact,
            &mut certificate_bound,
            &mut exact_ms_e_p,
        ],
    );
    let gaps = gap_histogram(events, 40);
    let error_flow = crate::moments::error_flow(design, q, w);
    let notes = simulation_notes(
        run,
        &NoteFacts {
            mismatch,
            fourth_moment_grows: crate::renewal::fourth_moment_grows(&error_flow, &run.process)?,
            moment_note,
            diverged_at: observer.diverged_at,
            baseline_diverged_at: baseline.as_ref().and_then(|b| b.diverged_at),
            no_sample: gaps.mean_gap.is_none(),
        },
    );
    Ok(SimulationReport {
        time,
        observer,
        ms_chi_tilde_mc,
        ms_chi_tilde_exact,
        ms_x_tilde_mc,
        ms_x_tilde_exact,
        certificate_bound,
        last_finite_time,
        sample_times: events.first().map(|e| e.times.clone()).unwrap_or_default(),
        max_gap: gaps.max_gap,
        gap_histogram: gaps,
        paths: run.paths,
        seed: run.seed,
        step: run.step,
        horizon: run.horizon,
        process: run.process,
        outside_theory: !theory,
        measurement_noise: run.noise,
        model_mismatch: mismatch,
        observer_source: (*source).into(),
        q: rows_of(q),
        w: rows_of(w),
        ms_decay_rate: exact_rates(design, q, w, rate)?.ms_decay_rate,
        baseline,
        notes,
        noise_gain: stationary_ms_e_p
            .filter(|_| run.noise > 0.0)
            .map(|s| s / (run.noise * run.noise)),
        exact_ms_e_p,
        stationary_ms_e_p,
        under_process: super::verify::ProcessAnswer::of(design, q, w, run.process)?,
    })
}

/// The contract on numbers (crate::finite): a diverging loop ends its arrays at the first grid
/// time where a number stops being finite, and says so. Returns the time grid as it ends and
/// the last finite time (None when nothing was cut). The baseline ends on its own.
fn end_at_first_non_finite(
    mut time: Vec<f64>,
    full: &[f64],
    observer: &mut FrontEndReport,
    baseline: Option<&mut FrontEndReport>,
    mut arrays: [&mut Option<Vec<f64>>; 6],
) -> (Vec<f64>, Option<f64>) {
    let end = arrays
        .iter()
        .map(|a| a.as_deref().map_or(usize::MAX, first_non_finite))
        .chain([observer.first_non_finite(&time)])
        .min()
        .unwrap_or(usize::MAX);
    let mut last_finite_time = None;
    if end < time.len() {
        observer.truncate(end, &time);
        for a in arrays.iter_mut() {
            if let Some(v) = a.as_mut() {
                v.truncate(end);
            }
        }
        last_finite_time = end.checked_sub(1).map(|k| time[k]);
        time.truncate(end);
    }
    if let Some(b) = baseline {
        let end = b.first_non_finite(full).min(time.len());
        b.truncate(end, full);
    }
    (time, last_finite_time)
}

/// The observer to simulate: given, or synthesized (and certified) at the scenario's (λ, γ),
/// with the certificate's cond(P) and γ for the bound [eq:27a].
#[allow(clippy::type_complexity)]
fn observer_for(
    model: &Model,
    design: &Design,
    progress: &mut dyn FnMut(Progress),
) -> Result<(
    DMatrix<f64>,
    DMatrix<f64>,
    &'static str,
    Option<(f64, DecayRate)>,
)> {
    let rate = model.sampling_rate;
    Ok(match &model.observer {
        Some((q, w)) => (q.clone(), w.clone(), "given", None),
        None => {
            let gamma = model.decay_rate.ok_or_else(|| {
                CoreError::invalid(
                    "synthesis.decay_rate",
                    "simulate needs an observer: give observer {Q, W}, or γ to synthesize one",
                )
            })?;
            progress(Progress::new(0.0, "synthesizing the observer"));
            let (r, observer) = synthesize_observer(design, rate, gamma, model.margin)?;
            let Some((q, w)) = observer else {
                return Err(CoreError::Design(format!(
                    "LMI (23) is infeasible at λ = {rate}, γ = {gamma}: no observer to simulate"
                )));
            };
            let cond = r
                .certificate
                .as_ref()
                .and_then(|c| c.condition_number)
                .map(|c| (c, gamma));
            (q, w, "synthesized", cond)
        }
    })
}

/// What the notes of a simulation depend on besides the settings.
struct NoteFacts {
    mismatch: bool,
    fourth_moment_grows: bool,
    moment_note: Option<String>,
    diverged_at: Option<f64>,
    baseline_diverged_at: Option<f64>,
    no_sample: bool,
}

/// The notes of a simulation report: what to trust and what was left out.
fn simulation_notes(run: &SimulationSettings, facts: &NoteFacts) -> Vec<String> {
    let mut notes = vec![
        "The Monte-Carlo second moment E‖χ̃‖² is dominated by rare long inter-sample gaps and converges slowly in the number of paths; the exact value is the one to trust.".to_string(),
    ];
    if !run.process.is_theory() {
        notes.push(format!("Sampling process {} is outside the theory (Poisson): the LMI certificate and the exact moments do not apply; exact_* outputs are null.", run.process.name()));
    }
    if facts.mismatch {
        notes.push("The simulated plant differs from the design model (simulation.true_plant): the exact mean still holds, the second moments of χ̃ and x̃ are not exact.".to_string());
    }
    if run.noise > 0.0 {
        notes.push(format!("Measurement noise of standard deviation {} on each sampled y_p: it does not change the mean; it adds a floor to the second moments (ms_chi_tilde_exact and ms_x_tilde_exact are the noiseless ones; exact_ms_e_p and stationary_ms_e_p include the noise).", run.noise));
    }
    if facts.fourth_moment_grows {
        notes.push(format!("The fourth moment of χ̃ grows under {} sampling here (e.g. λ ≤ 4 max Re eig M for Poisson, docs/math.md 7b.10): the Monte-Carlo E‖χ̃‖² then has a relative error that grows exponentially with t, whatever the number of paths.", run.process.name()));
    }
    notes.extend(facts.moment_note.clone());
    if let Some(t) = facts.diverged_at {
        notes.push(format!("The closed loop diverged: at t = {t} s a number stopped being finite, so time and every array end just before it (diverged_at, last_finite_time)."));
    }
    if let Some(t) = facts.baseline_diverged_at {
        notes.push(format!(
            "The zero-order-hold baseline diverged at t = {t} s: its arrays end just before it."
        ));
    }
    if run.paths == 1 {
        notes.push(
            "One path: the standard error of the mean is undefined and omitted (stderr_e_p)."
                .to_string(),
        );
    }
    if facts.no_sample {
        notes.push(
            "No path has a sample within the horizon: the mean gap is undefined and omitted."
                .to_string(),
        );
    }
    notes
}
