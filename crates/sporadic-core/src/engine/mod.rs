//! The exact Monte-Carlo engine of the sampled closed loop (docs/math.md §8): batches of paths
//! stepped on the time grid, exact between and at the samples.
//!
//! Exactness. Between samples the state flows by s' = F s; the grid step is Φ_h = e^{Fh}. A
//! sample changes only the p components χ₂ (or the held sample of the zero-order hold):
//! s⁺ = s + E Δ with Δ = L s⁻ + v (v the measurement noise). For a sample at t_j + τ inside a
//! grid step, linearity gives
//!
//! ```text
//! s(t_{j+1}) = Φ_h s(t_j) + Σ_i e^{F(h − τ_i)} E Δ_i,
//! Δ_i = L e^{F τ_i} s(t_j) + Σ_{l<i} L e^{F(τ_i − τ_l)} E Δ_l + v_i,
//! ```
//!
//! so an event needs the p rows L e^{Fτ} and the p columns e^{Fσ} E, not a matrix exponential:
//! [`propagator`] tabulates them. Paths run in batches of [`LANES`], the state stored
//! component-major so the grid step is a sparse-row × batch product over contiguous lanes
//! ([`kernels`]). The batch partition depends only on the number of paths, and each path has
//! its own random stream, so results do not depend on the number of threads. Per-time
//! statistics of the paths are in [`statistics`].

pub(crate) mod kernels;
pub(crate) mod propagator;
pub mod statistics;
mod wire;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::cancel::CancelToken;
use crate::closed_loop::ClosedLoop;
use crate::error::{CoreError, Result};
use crate::progress::Progress;
use crate::sampling::PathEvents;
#[cfg(target_arch = "x86_64")]
use kernels::{SimdLevel, simd_level};
use kernels::{sparse_row_times, squared_norm_batch, step_batch};
use propagator::{Propagator, SparseRows};

/// Paths per batch (the width of the vectorized kernel).
pub const LANES: usize = 32;

/// What one run of the engine is asked to do.
#[derive(Clone, Debug)]
pub struct EngineRequest<'a> {
    pub closed_loop: &'a ClosedLoop,
    pub initial_state: DVector<f64>,
    pub horizon: f64,
    pub step: f64,
    pub steps: usize,
    pub paths: usize,
    /// Sample events of each path (the same for the observer and the baseline).
    pub events: &'a [PathEvents],
    pub displayed: usize,
    /// Read-outs whose squared norms are averaged: (name, rows), e.g. χ̃ and x̃.
    pub squared_norms: Vec<(&'static str, DMatrix<f64>)>,
}

/// The full-state record of a displayed path.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DisplayedPath {
    pub index: usize,
    pub sample_times: Vec<f64>,
    /// [time][component] on the grid.
    pub e_p: Vec<Vec<f64>>,
    /// The front end's estimate ê_p on the grid: H2 χ₁ for the observer (it flows between
    /// samples by the observer's own model), the held sample for the zero-order hold.
    pub e_p_hat: Vec<Vec<f64>>,
    pub y_p: Vec<Vec<f64>>,
    pub y_w: Vec<Vec<f64>>,
    pub u: Vec<Vec<f64>>,
    pub x_p: Vec<Vec<f64>>,
    /// The full state just before and after each sample.
    pub jumps: Vec<JumpRecord>,
}

impl DisplayedPath {
    /// The first grid index with a non-finite value, of the series or of a sample's record
    /// (mapped to the first grid time at or after it); `time` is the run's grid.
    pub(crate) fn first_non_finite(&self, time: &[f64]) -> usize {
        use statistics::first_non_finite_row as row;
        let jump = self
            .jumps
            .iter()
            .find(|j| {
                j.before
                    .iter()
                    .chain(&j.after)
                    .chain(&j.measured_y_p)
                    .chain(&j.sampled_e_p)
                    .chain(&j.e_p_hat)
                    .chain(&j.reset)
                    .any(|v| !v.is_finite())
            })
            .map_or(usize::MAX, |j| time.partition_point(|t| *t < j.time));
        [
            row(&self.e_p),
            row(&self.e_p_hat),
            row(&self.y_p),
            row(&self.y_w),
            row(&self.u),
            row(&self.x_p),
            jump,
        ]
        .into_iter()
        .min()
        .unwrap_or(0)
    }

    /// Keeps the first `len` grid times of `time`, and the samples before the first dropped
    /// time.
    pub(crate) fn truncate(&mut self, len: usize, time: &[f64]) {
        for series in [
            &mut self.e_p,
            &mut self.e_p_hat,
            &mut self.y_p,
            &mut self.y_w,
            &mut self.u,
            &mut self.x_p,
        ] {
            series.truncate(len);
        }
        if let Some(&end) = time.get(len) {
            self.sample_times.retain(|t| *t < end);
            self.jumps.retain(|j| j.time < end);
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct JumpRecord {
    pub time: f64,
    pub before: Vec<f64>,
    pub after: Vec<f64>,
    /// y_p(t_k) as sampled (with noise).
    pub measured_y_p: Vec<f64>,
    /// e_p(t_k) as sampled (with noise): what the front end receives.
    pub sampled_e_p: Vec<f64>,
    /// ê_p(t_k⁻), the estimate just before the sample.
    pub e_p_hat: Vec<f64>,
    /// What the sample resets: the innovation χ₂⁺ = e_p(t_k) − ê_p(t_k⁻) for the observer
    /// [eq:h.o], the held value y_hold⁺ = e_p(t_k) for the zero-order hold.
    pub reset: Vec<f64>,
}

/// e_p of every path on the grid, kept in the engine's batches: batch b holds paths
/// b·LANES.. as [time][lane][component].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EpSamples {
    #[serde(with = "wire::arrays")]
    batches: Vec<Vec<f64>>,
    paths: usize,
    steps: usize,
    p: usize,
}

impl EpSamples {
    /// e_p component `r` of every path at the grid times `t0..t0 + block`, into `tile` laid
    /// out [path][time − t0] with rows of [`statistics::TIME_BLOCK`] (entries beyond `block`
    /// are left as they were).
    pub(crate) fn tile(&self, t0: usize, block: usize, r: usize, tile: &mut [f64]) {
        const ROW: usize = statistics::TIME_BLOCK;
        for (b, batch) in self.batches.iter().enumerate() {
            let count = LANES.min(self.paths - b * LANES);
            let rows = &mut tile[b * LANES * ROW..(b * LANES + count) * ROW];
            for k in 0..block {
                let base = (t0 + k) * count * self.p;
                for (l, row) in rows.chunks_exact_mut(ROW).enumerate() {
                    row[k] = batch[base + l * self.p + r];
                }
            }
        }
    }

    /// e_p component `r` of every path at grid time `t`, in path order, into `out`.
    #[cfg(test)]
    pub(crate) fn at(&self, t: usize, r: usize, out: &mut Vec<f64>) {
        out.clear();
        for (b, batch) in self.batches.iter().enumerate() {
            let count = LANES.min(self.paths - b * LANES);
            let base = t * count * self.p;
            out.extend((0..count).map(|l| batch[base + l * self.p + r]));
        }
    }
}

/// Raw per-path output of the engine.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EngineOutput {
    pub e_p: EpSamples,
    /// Σ over paths of each squared norm, per time (in path order).
    #[serde(with = "wire::arrays")]
    pub squared_norm_sums: Vec<Vec<f64>>,
    pub displayed: Vec<DisplayedPath>,
}

struct Readouts {
    error: SparseRows,
    estimate: DMatrix<f64>,
    reset: std::ops::Range<usize>,
    y_p: DMatrix<f64>,
    y_w: DMatrix<f64>,
    u: DMatrix<f64>,
    x_p: DMatrix<f64>,
}

fn readouts(cl: &ClosedLoop) -> Readouts {
    let d = cl.layout.dim;
    let p = cl.error_output.nrows();
    let np = cl.layout.x_p.len();
    // e_p = y_p − y_w: split the read-out by the columns of x_p and w.
    let split = |range: &std::ops::Range<usize>, sign: f64| {
        DMatrix::from_fn(p, d, |r, c| {
            if range.contains(&c) {
                sign * cl.error_output[(r, c)]
            } else {
                0.0
            }
        })
    };
    Readouts {
        error: SparseRows::of(&cl.error_output),
        estimate: cl.estimate_output.clone(),
        reset: cl.layout.chi2.clone(),
        y_p: split(&cl.layout.x_p, 1.0),
        y_w: split(&cl.layout.w, -1.0),
        u: cl.input_output.clone(),
        x_p: DMatrix::from_fn(np, d, |r, c| {
            if c == cl.layout.x_p.start + r {
                1.0
            } else {
                0.0
            }
        }),
    }
}

fn rows_of_vec(m: &DMatrix<f64>, s: &DVector<f64>) -> Vec<f64> {
    rows_times(m, |j| s[j])
}

/// M s for a state given by its components, computed as nalgebra's matrix × vector product
/// does (y = M[:, 0] s₀, then y = M[:, j] s_j + y for j = 1, 2, …: the same bits) but into
/// the one vector kept, without its two allocations per product (a displayed path records
/// five of these at every grid time).
fn rows_times(m: &DMatrix<f64>, s: impl Fn(usize) -> f64) -> Vec<f64> {
    let rows = m.nrows();
    let mut y = vec![0.0; rows];
    for (j, column) in m.as_slice().chunks_exact(rows.max(1)).enumerate() {
        let sj = s(j);
        if j == 0 {
            y.iter_mut()
                .zip(column)
                .for_each(|(yi, &mij)| *yi = mij * sj);
        } else {
            y.iter_mut()
                .zip(column)
                .for_each(|(yi, &mij)| *yi += mij * sj);
        }
    }
    y
}

/// One lane's jump at a sample: (delay τ into the step, Δ).
struct PendingJump {
    lane: usize,
    tau: f64,
    delta: [f64; MAX_OUTPUTS],
}

/// Most regulated outputs p (scenario limit).
const MAX_OUTPUTS: usize = crate::limits::LIMITS.outputs;

/// Records e_p (into `e_p[time][lane][component]`) and the squared norms at one grid time.
struct Recorder<'a> {
    out: &'a Readouts,
    norms: &'a [SparseRows],
    count: usize,
    p: usize,
}

impl Recorder<'_> {
    #[inline(always)]
    fn record<const FMA: bool>(&self, s: &[f64], e_p: &mut [f64], sums: &mut [f64]) {
        let mut y = [0.0; LANES];
        for (r, row) in self.out.error.0.iter().enumerate() {
            sparse_row_times::<FMA>(row, s, &mut y);
            for (l, yl) in y.iter().enumerate().take(self.count) {
                e_p[l * self.p + r] = *yl;
            }
        }
        let mut acc = [0.0; LANES];
        for (k, rows) in self.norms.iter().enumerate() {
            squared_norm_batch::<FMA>(rows, s, &mut acc);
            sums[k] = acc[..self.count].iter().sum();
        }
    }
}

/// One batch of paths `first..first + count` (count ≤ [`LANES`]) in flight: the state at the
/// grid time it has reached and what its displayed paths have recorded. The run records its
/// grid times in order, in as many calls as the caller likes ([`BatchRun::record_times`]):
/// all at once for a share, a chunk at a time when the statistics are computed as the
/// engine goes ([`run_engine_streaming`]); the numbers are the same.
struct BatchRun<'r, 'a> {
    req: &'r EngineRequest<'a>,
    prop: &'r Propagator,
    out: &'r Readouts,
    norms: &'r [SparseRows],
    first: usize,
    count: usize,
    /// The next grid time to record (the state is at the one before, or at 0 before any).
    next_time: usize,
    s: Vec<f64>,
    next: Vec<f64>,
    /// Each lane's next sample.
    cursor: Vec<usize>,
    displayed_here: Vec<usize>,
    displayed: Vec<DisplayedPath>,
    column: Vec<f64>,
    correction: Vec<f64>,
    scratch: Vec<f64>,
    pending: Vec<PendingJump>,
}

impl<'r, 'a> BatchRun<'r, 'a> {
    fn new(
        req: &'r EngineRequest<'a>,
        prop: &'r Propagator,
        out: &'r Readouts,
        norms: &'r [SparseRows],
        first: usize,
        count: usize,
    ) -> Self {
        let (d, p, steps) = (prop.d, prop.p, req.steps);
        let mut s = vec![0.0; d * LANES];
        for i in 0..d {
            s[i * LANES..i * LANES + count].fill(req.initial_state[i]);
        }
        let displayed_here: Vec<usize> =
            (0..count).filter(|&l| first + l < req.displayed).collect();
        let displayed = displayed_here
            .iter()
            .map(|&l| DisplayedPath {
                index: first + l,
                sample_times: req.events[first + l].times.clone(),
                e_p: Vec::with_capacity(steps + 1),
                e_p_hat: Vec::with_capacity(steps + 1),
                y_p: Vec::with_capacity(steps + 1),
                y_w: Vec::with_capacity(steps + 1),
                u: Vec::with_capacity(steps + 1),
                x_p: Vec::with_capacity(steps + 1),
                jumps: Vec::new(),
            })
            .collect();
        Self {
            req,
            prop,
            out,
            norms,
            first,
            count,
            next_time: 0,
            s,
            next: vec![0.0; d * LANES],
            cursor: vec![0usize; count],
            displayed_here,
            displayed,
            column: vec![0.0; d],
            correction: vec![0.0; d],
            scratch: vec![0.0; d * p],
            pending: Vec::new(),
        }
    }

    /// e_p of the batch's lanes per time, the values one grid time holds.
    fn stride(&self) -> usize {
        self.count * self.prop.p
    }

    /// Records the grid times `times` (the next ones, in order) into `e_p`, laid out
    /// [time − times.start][lane][component], and the per-time sums of the squared norms
    /// into `norm_sums`, [time − times.start][read-out]; compiled for the best instruction
    /// set the CPU has (the arithmetic differs only by fused multiply-adds; the batch
    /// partition never depends on it).
    fn record_times(
        &mut self,
        times: std::ops::Range<usize>,
        e_p: &mut [f64],
        norm_sums: &mut [f64],
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            let level = simd_level();
            if level >= SimdLevel::Avx512 {
                // SAFETY: `simd_level` checked that the CPU has the features.
                return unsafe { record_times_avx512(self, times, e_p, norm_sums) };
            }
            if level >= SimdLevel::Avx2 {
                // SAFETY: as above.
                return unsafe { record_times_avx2(self, times, e_p, norm_sums) };
            }
        }
        self.record_times_impl::<false>(times, e_p, norm_sums)
    }

    #[inline(always)]
    fn record_times_impl<const FMA: bool>(
        &mut self,
        times: std::ops::Range<usize>,
        e_p: &mut [f64],
        norm_sums: &mut [f64],
    ) {
        debug_assert_eq!(
            times.start, self.next_time,
            "grid times are recorded in order"
        );
        let (stride, nn) = (self.stride(), self.norms.len());
        let recorder = Recorder {
            out: self.out,
            norms: self.norms,
            count: self.count,
            p: self.prop.p,
        };
        for (k, t) in times.clone().enumerate() {
            if t > 0 {
                self.step::<FMA>(t - 1);
            }
            recorder.record::<FMA>(
                &self.s,
                &mut e_p[k * stride..(k + 1) * stride],
                &mut norm_sums[k * nn..(k + 1) * nn],
            );
            self.record_displayed();
        }
        self.next_time = times.end;
    }

    /// The displayed paths' full records at the current grid time.
    fn record_displayed(&mut self) {
        let out = self.out;
        for (dp, &l) in self.displayed.iter_mut().zip(&self.displayed_here) {
            let state = |i: usize| self.s[i * LANES + l];
            let y_p = rows_times(&out.y_p, state);
            let y_w = rows_times(&out.y_w, state);
            dp.e_p
                .push(y_p.iter().zip(&y_w).map(|(a, b)| a - b).collect());
            dp.e_p_hat.push(rows_times(&out.estimate, state));
            dp.y_p.push(y_p);
            dp.y_w.push(y_w);
            dp.u.push(rows_times(&out.u, state));
            dp.x_p.push(rows_times(&out.x_p, state));
        }
    }

    /// Grid step j: the state from t_j to t_{j+1}, exact through the samples in (t_j, t_{j+1}].
    #[inline(always)]
    fn step<const FMA: bool>(&mut self, j: usize) {
        let (req, prop, out) = (self.req, self.prop, self.out);
        let (d, p, steps, h) = (prop.d, prop.p, req.steps, req.step);
        let (first, count) = (self.first, self.count);
        let t0 = j as f64 * h;
        let t1 = if j + 1 == steps {
            req.horizon
        } else {
            (j + 1) as f64 * h
        };
        let Self {
            s,
            next,
            cursor,
            displayed_here,
            displayed,
            column,
            correction,
            scratch,
            pending,
            ..
        } = self;
        // Samples in (t0, t1]: their jumps Δ_i, computed from s(t0) before the batch step.
        pending.clear();
        for l in 0..count {
            let events = &req.events[first + l];
            let start = cursor[l];
            let mut end = start;
            while end < events.len() && events.times[end] <= t1 {
                end += 1;
            }
            if end == start {
                continue;
            }
            cursor[l] = end;
            for (i, c) in column.iter_mut().enumerate() {
                *c = s[i * LANES + l];
            }
            let first_pending = pending.len();
            for sample in start..end {
                let time = events.times[sample];
                let mut noise = [0.0; MAX_OUTPUTS];
                events.noise_of(sample, p, &mut noise);
                let tau = (time - t0).clamp(0.0, h);
                let mut delta = [0.0; MAX_OUTPUTS];
                prop.rows_times(tau, column, &mut delta[..p]);
                for earlier in &pending[first_pending..] {
                    prop.inter_times(tau - earlier.tau, &earlier.delta[..p], &mut delta[..p]);
                }
                // Only displayed paths need the full state at the sample.
                if let Some(k) = displayed_here.iter().position(|&x| x == l) {
                    let mut before = prop.full_times(tau, &DVector::from_column_slice(column));
                    for earlier in &pending[first_pending..] {
                        let mut add = vec![0.0; d];
                        prop.cols_times(tau - earlier.tau, &earlier.delta[..p], &mut add, scratch);
                        before += DVector::from_vec(add);
                    }
                    let mut after = before.clone();
                    for (r, &comp) in prop.jump_components.iter().enumerate() {
                        after[comp] += delta[r] + noise[r];
                    }
                    let y = rows_of_vec(&out.y_p, &before);
                    let y_w = rows_of_vec(&out.y_w, &before);
                    displayed[k].jumps.push(JumpRecord {
                        time,
                        measured_y_p: y.iter().zip(&noise).map(|(a, b)| a + b).collect(),
                        sampled_e_p: (0..p).map(|r| y[r] - y_w[r] + noise[r]).collect(),
                        e_p_hat: rows_of_vec(&out.estimate, &before),
                        reset: out.reset.clone().map(|i| after[i]).collect(),
                        before: before.iter().copied().collect(),
                        after: after.iter().copied().collect(),
                    });
                }
                for (dv, nv) in delta[..p].iter_mut().zip(&noise) {
                    *dv += nv;
                }
                pending.push(PendingJump {
                    lane: l,
                    tau,
                    delta,
                });
            }
        }
        step_batch::<FMA>(&prop.phi, s, next);
        let mut i = 0;
        while i < pending.len() {
            let lane = pending[i].lane;
            correction.fill(0.0);
            while i < pending.len() && pending[i].lane == lane {
                prop.cols_times(
                    h - pending[i].tau,
                    &pending[i].delta[..p],
                    correction,
                    scratch,
                );
                i += 1;
            }
            for (r, c) in correction.iter().enumerate() {
                next[r * LANES + lane] += c;
            }
        }
        std::mem::swap(s, next);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn record_times_avx512(
    run: &mut BatchRun<'_, '_>,
    times: std::ops::Range<usize>,
    e_p: &mut [f64],
    norm_sums: &mut [f64],
) {
    run.record_times_impl::<true>(times, e_p, norm_sums)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn record_times_avx2(
    run: &mut BatchRun<'_, '_>,
    times: std::ops::Range<usize>,
    e_p: &mut [f64],
    norm_sums: &mut [f64],
) {
    run.record_times_impl::<true>(times, e_p, norm_sums)
}

/// Simulates one batch of paths `first..first + count` over the whole grid.
fn run_batch(
    req: &EngineRequest<'_>,
    prop: &Propagator,
    out: &Readouts,
    norms: &[SparseRows],
    first: usize,
    count: usize,
) -> EngineOutput {
    let mut run = BatchRun::new(req, prop, out, norms, first, count);
    let (times, stride, nn) = (req.steps + 1, run.stride(), norms.len());
    let mut e_p_time = vec![0.0; times * stride];
    let mut norm_time = vec![0.0; times * nn];
    run.record_times(0..times, &mut e_p_time, &mut norm_time);
    let squared_norm_sums = (0..nn)
        .map(|k| (0..times).map(|t| norm_time[t * nn + k]).collect())
        .collect();
    EngineOutput {
        e_p: EpSamples {
            batches: vec![e_p_time],
            paths: count,
            steps: req.steps,
            p: prop.p,
        },
        squared_norm_sums,
        displayed: run.displayed,
    }
}

/// Refuses a grid step the event tables of `cl` cannot serve (too stiff, tables too big),
/// before any sample is drawn.
pub fn check_step(cl: &ClosedLoop, step: f64) -> Result<()> {
    propagator::sub_grid(cl, step).map(|_| ())
}

/// How many batches of [`LANES`] paths a run of `paths` paths has: the partition that every
/// share of a pool of workers cuts along.
pub fn batch_count(paths: usize) -> usize {
    paths.div_ceil(LANES)
}

/// The raw output of the batches `first_batch..first_batch + batches.len()` of a run, one
/// [`EngineOutput`] per batch: what a worker of a pool computes for its share.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EngineShare {
    pub first_batch: usize,
    pub batches: Vec<EngineOutput>,
}

/// Runs all paths in batches on `threads` threads; the output is in path order and does not
/// depend on `threads`.
pub fn run_engine(
    req: &EngineRequest<'_>,
    threads: usize,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
    label: &str,
) -> Result<EngineOutput> {
    let all = 0..batch_count(req.paths);
    let share = run_engine_share(req, all, threads, cancel, progress, label)?;
    merge_shares(req, vec![share])
}

/// Runs the batches `batches` of the run (a share of a pool's work) on `threads` threads.
pub fn run_engine_share(
    req: &EngineRequest<'_>,
    batches: std::ops::Range<usize>,
    threads: usize,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
    label: &str,
) -> Result<EngineShare> {
    if req.steps == 0 || req.paths == 0 {
        return Err(CoreError::Invalid {
            field: "simulation".into(),
            message: "needs at least one path and one step".into(),
        });
    }
    let batches =
        batches.start.min(batch_count(req.paths))..batches.end.min(batch_count(req.paths));
    let first_batch = batches.start;
    let prop = Propagator::new(req.closed_loop, req.step)?;
    let out = readouts(req.closed_loop);
    let norms: Vec<SparseRows> = req
        .squared_norms
        .iter()
        .map(|(_, m)| SparseRows::of(m))
        .collect();
    let total = batches.len();
    let share_paths = (batches.end * LANES).min(req.paths) - (first_batch * LANES).min(req.paths);
    let mut done = 0usize;
    let results = crate::parallel::map_indexed(
        total,
        threads,
        |k| {
            cancel.check()?;
            let first = (first_batch + k) * LANES;
            let count = LANES.min(req.paths - first);
            Ok(run_batch(req, &prop, &out, &norms, first, count))
        },
        &mut |_, _: &Result<EngineOutput>| {
            done += 1;
            progress(Progress {
                fraction: done as f64 / total as f64,
                message: format!(
                    "{label}: {} of {} paths",
                    (done * LANES).min(share_paths),
                    share_paths
                ),
            });
        },
    );
    Ok(EngineShare {
        first_batch,
        batches: results.into_iter().collect::<Result<Vec<_>>>()?,
    })
}

/// Grid times the streaming engine runs between two rounds of statistics (a multiple of
/// [`statistics::TIME_BLOCK`]): 2000 paths × 256 times of e_p are 4 MB, reused chunk after
/// chunk.
const STREAM_CHUNK: usize = 256;

/// A batch of the streaming engine with its chunk's records: e_p as [time][lane][component],
/// the squared norms' sums as [time][read-out].
struct ChunkedBatch<'r, 'a> {
    run: BatchRun<'r, 'a>,
    e_p: Vec<f64>,
    norm_sums: Vec<f64>,
}

/// A whole run reduced to what a report needs: the per-time statistics of e_p, the sums of
/// the squared norms and the displayed paths.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineSummary {
    pub statistics: statistics::PathStatistics,
    /// Σ over paths of each squared norm, per time (in path order).
    pub squared_norm_sums: Vec<Vec<f64>>,
    pub displayed: Vec<DisplayedPath>,
}

impl EngineSummary {
    /// The summary of a run whose every path's e_p is at hand (a pool's merged shares).
    pub fn of(output: EngineOutput) -> Self {
        Self {
            statistics: statistics::statistics(&output.e_p),
            squared_norm_sums: output.squared_norm_sums,
            displayed: output.displayed,
        }
    }
}

/// Runs all paths and computes their statistics as it goes, [`STREAM_CHUNK`] grid times at a
/// time: every batch records a chunk (on `threads` threads), the statistics take it, the
/// chunk's memory serves the next. The answer is [`EngineSummary::of`] [`run_engine`]'s, bit
/// for bit, without the run's whole e_p in memory (paths × steps × p values: 96 MB for
/// 2000 paths × 6000 steps, whose first touch, page faults and zeroing by the kernel, was
/// ~12 % of a `simulate`).
pub fn run_engine_streaming(
    req: &EngineRequest<'_>,
    threads: usize,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
    label: &str,
) -> Result<EngineSummary> {
    if req.steps == 0 || req.paths == 0 {
        return Err(CoreError::Invalid {
            field: "simulation".into(),
            message: "needs at least one path and one step".into(),
        });
    }
    let prop = Propagator::new(req.closed_loop, req.step)?;
    let out = readouts(req.closed_loop);
    let norms: Vec<SparseRows> = req
        .squared_norms
        .iter()
        .map(|(_, m)| SparseRows::of(m))
        .collect();
    let (p, nn, times) = (prop.p, norms.len(), req.steps + 1);
    let chunk = STREAM_CHUNK.min(times);
    let runs: Vec<std::sync::Mutex<ChunkedBatch<'_, '_>>> = (0..batch_count(req.paths))
        .map(|b| {
            let first = b * LANES;
            let run = BatchRun::new(
                req,
                &prop,
                &out,
                &norms,
                first,
                LANES.min(req.paths - first),
            );
            std::sync::Mutex::new(ChunkedBatch {
                e_p: vec![0.0; chunk * run.stride()],
                norm_sums: vec![0.0; chunk * nn],
                run,
            })
        })
        .collect();
    let mut builder = statistics::StatisticsBuilder::new(req.paths, req.steps, p);
    let mut sums = vec![vec![0.0; times]; nn];
    let mut e_p = EpSamples {
        batches: Vec::with_capacity(runs.len()),
        paths: req.paths,
        steps: 0,
        p,
    };
    for start in (0..times).step_by(chunk) {
        cancel.check()?;
        let range = start..(start + chunk).min(times);
        crate::parallel::map_indexed(
            runs.len(),
            threads,
            |b| {
                // A cancelled run stops at its next batch (the chunk is then abandoned); a
                // poisoned lock is a panic in another batch, which `map_indexed` re-raises.
                if cancel.check().is_err() {
                    return;
                }
                if let Ok(mut guard) = runs[b].lock() {
                    let ChunkedBatch {
                        run,
                        e_p,
                        norm_sums,
                    } = &mut *guard;
                    run.record_times(range.clone(), e_p, norm_sums);
                }
            },
            &mut |_, _| {},
        );
        cancel.check()?;
        // The batches' sums are added in batch order, as `merge_shares` adds them.
        e_p.batches.clear();
        for b in &runs {
            let mut guard = b
                .lock()
                .map_err(|_| CoreError::Internal("a batch of the Monte-Carlo panicked".into()))?;
            for (k, sum) in sums.iter_mut().enumerate() {
                for (t, acc) in range.clone().zip(&mut sum[range.clone()]) {
                    *acc += guard.norm_sums[(t - range.start) * nn + k];
                }
            }
            e_p.batches.push(std::mem::take(&mut guard.e_p));
        }
        e_p.steps = range.len() - 1;
        builder.add(&e_p, range.start);
        for (b, buffer) in runs.iter().zip(e_p.batches.drain(..)) {
            if let Ok(mut guard) = b.lock() {
                guard.e_p = buffer;
            }
        }
        progress(Progress {
            fraction: range.end as f64 / times as f64,
            message: format!(
                "{label}: {} paths to t = {:.4} of {} s",
                req.paths,
                if range.end == times {
                    req.horizon
                } else {
                    (range.end - 1) as f64 * req.step
                },
                req.horizon
            ),
        });
    }
    let mut displayed = Vec::new();
    for b in runs {
        let batch = b
            .into_inner()
            .map_err(|_| CoreError::Internal("a batch of the Monte-Carlo panicked".into()))?;
        displayed.extend(batch.run.displayed);
    }
    Ok(EngineSummary {
        statistics: builder.finish(),
        squared_norm_sums: sums,
        displayed,
    })
}

/// The run's output from shares that cover its batches (in any order): the batches are
/// concatenated and their sums added in batch order, so the answer does not depend on how
/// the batches were shared.
pub fn merge_shares(req: &EngineRequest<'_>, mut shares: Vec<EngineShare>) -> Result<EngineOutput> {
    shares.retain(|s| !s.batches.is_empty());
    shares.sort_by_key(|s| s.first_batch);
    let batches = batch_count(req.paths);
    let mut next = 0;
    for s in &shares {
        if s.first_batch != next {
            return Err(CoreError::Internal(format!(
                "the Monte-Carlo's shares do not cover batch {next} of {batches}"
            )));
        }
        next += s.batches.len();
    }
    if next != batches {
        return Err(CoreError::Internal(format!(
            "the Monte-Carlo's shares hold {next} of its {batches} batches"
        )));
    }
    let p = req.closed_loop.error_output.nrows();
    let mut e_p = EpSamples {
        batches: Vec::with_capacity(batches),
        paths: req.paths,
        steps: req.steps,
        p,
    };
    let mut sums = vec![vec![0.0; req.steps + 1]; req.squared_norms.len()];
    let mut displayed = Vec::new();
    for r in shares.into_iter().flat_map(|s| s.batches) {
        e_p.batches.extend(r.e_p.batches);
        for (acc, part) in sums.iter_mut().zip(&r.squared_norm_sums) {
            for (a, v) in acc.iter_mut().zip(part) {
                *a += v;
            }
        }
        displayed.extend(r.displayed);
    }
    Ok(EngineOutput {
        e_p,
        squared_norm_sums: sums,
        displayed,
    })
}
