//! Exact Monte-Carlo of the sampled closed loop (MATH.md §8) and its statistics.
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
//! so an event needs the p rows L e^{Fτ} and the p columns e^{Fσ} E, not a matrix exponential.
//! They come from tables on a sub-grid σ_j = j h/M (computed once by `expm`) times a Taylor
//! series in the remainder r < h/M, with M chosen so that ‖F‖ h/M ≤ 1/4 and enough terms
//! that the truncation is below 1e-20 relative: exact to rounding, at O(K p d) per event.
//!
//! Speed. Paths are simulated in batches of [`LANES`], the state stored component-major so
//! the grid step is a sparse-row × batch product over contiguous lanes (vectorized; with FMA
//! on x86-64 CPUs that have it, with SIMD128 on wasm32). The batch partition depends only on
//! the number of paths, and each path has its own random stream, so results do not depend on
//! the number of threads.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::cancel::CancelToken;
use crate::closed_loop::ClosedLoop;
use crate::error::{CoreError, Result};
use crate::linalg::{expm, norm1};
use crate::sampling::{PathRng, SampleEvent, SamplingProcess, path_events};
use crate::synthesis::Progress;

/// Paths per batch (the width of the vectorized kernel).
pub const LANES: usize = 32;

/// Most Taylor terms of the event tables (θ ≤ 1/4 needs about 15).
const MAX_TERMS: usize = 40;

/// Most numbers the event tables may hold (160 MB).
const MAX_TABLE_ENTRIES: usize = 20_000_000;

/// Most paths, grid steps, and stored e_p values a run may have (docs/scenario.md, limits).
pub const MAX_PATHS: usize = 100_000;
pub const MAX_STEPS: usize = 200_000;
pub const MAX_STORED_VALUES: usize = 20_000_000;
/// Most paths whose full trajectories are returned.
pub const MAX_DISPLAYED_PATHS: usize = 16;

/// Sparse rows of a matrix (exact zeros dropped).
#[derive(Clone, Debug)]
struct SparseRows(Vec<Vec<(usize, f64)>>);

impl SparseRows {
    fn of(m: &DMatrix<f64>) -> Self {
        Self(
            (0..m.nrows())
                .map(|i| {
                    (0..m.ncols())
                        .filter(|&j| m[(i, j)] != 0.0)
                        .map(|j| (j, m[(i, j)]))
                        .collect()
                })
                .collect(),
        )
    }
}

/// Exact propagation of one linear jump system s' = F s, s⁺ = s + E (L s + v) on a grid of
/// step h (see the module documentation).
#[derive(Clone, Debug)]
pub struct Propagator {
    d: usize,
    p: usize,
    /// Sub-grid spacing σ = h / M.
    sigma: f64,
    m: usize,
    terms: usize,
    phi: SparseRows,
    /// 1/k!
    inv_factorial: Vec<f64>,
    /// R[j][k] = L e^{F jσ} F^k, (p × d) row-major, j = 0..=M.
    rows: Vec<f64>,
    /// C[j][k] = e^{F jσ} F^k E, (d × p) row-major.
    cols: Vec<f64>,
    /// G[j][k] = L e^{F jσ} F^k E, (p × p).
    inter: Vec<f64>,
    /// e^{F jσ}, for the displayed paths' full states at samples.
    full: Vec<DMatrix<f64>>,
    flow: DMatrix<f64>,
    /// Components that jump (E selects them).
    jump_components: Vec<usize>,
}

impl Propagator {
    /// Tables for the closed loop `cl` and grid step `h`.
    pub fn new(cl: &ClosedLoop, h: f64) -> Result<Self> {
        let d = cl.layout.dim;
        let jump_components: Vec<usize> = cl.layout.chi2.clone().collect();
        let p = jump_components.len();
        // L = (J − I) restricted to the jumping rows; J − I must vanish elsewhere.
        let jmi = &cl.jump - DMatrix::<f64>::identity(d, d);
        for i in 0..d {
            if !jump_components.contains(&i) && jmi.row(i).iter().any(|v| *v != 0.0) {
                return Err(CoreError::Numerical(format!(
                    "jump changes component {i}, not only the sampled ones"
                )));
            }
        }
        let l = DMatrix::from_fn(p, d, |r, c| jmi[(jump_components[r], c)]);
        let e = DMatrix::from_fn(d, p, |i, r| if i == jump_components[r] { 1.0 } else { 0.0 });
        let flow = cl.flow.clone();
        let theta = norm1(&flow) * h;
        let m = if theta <= 0.25 {
            1
        } else {
            (theta / 0.25).log2().ceil().exp2() as usize
        };
        if m > 1 << 14 {
            return Err(CoreError::Invalid {
                field: "simulation.step".into(),
                message: format!(
                    "‖F_cl‖·h = {theta:.3e} is too stiff for this step; use a smaller step"
                ),
            });
        }
        // The tables hold (M + 1)(d² + K p (2d + p)) numbers; refuse what would not fit in a
        // browser tab rather than run out of memory.
        let entries = (m + 1) * (d * d + 2 * MAX_TERMS.min(20) * p * d + 20 * p * p);
        if entries > MAX_TABLE_ENTRIES {
            return Err(CoreError::Invalid {
                field: "simulation.step".into(),
                message: format!(
                    "the closed loop is too stiff for this step (‖F_cl‖·h = {theta:.3e}: the event tables would need {} MB); use a smaller step",
                    entries * 8 / 1_000_000
                ),
            });
        }
        let sigma = h / m as f64;
        // Truncation of the Taylor series of e^{Fr}, r < σ: θ^K/K! · e^θ with θ ≤ 1/4.
        let th = norm1(&flow) * sigma;
        let mut terms = 1;
        let mut bound = th;
        while bound > 1e-20 && terms < MAX_TERMS {
            terms += 1;
            bound *= th / terms as f64;
        }
        let inv_factorial: Vec<f64> = (0..terms)
            .scan(1.0, |f, k| {
                if k > 0 {
                    *f /= k as f64;
                }
                Some(*f)
            })
            .collect();
        // e^{F jσ}: an exponential every 64 sub-steps, products in between (error ≤ 64 ulp).
        let step = expm(&(&flow * sigma))?;
        let mut full = Vec::with_capacity(m + 1);
        for j in 0..=m {
            if j % 64 == 0 {
                full.push(if j == 0 {
                    DMatrix::identity(d, d)
                } else {
                    expm(&(&flow * (j as f64 * sigma)))?
                });
            } else {
                let prev = &full[j - 1];
                full.push(prev * &step);
            }
        }
        let phi = SparseRows::of(&expm(&(&flow * h))?);
        // F^k E and L F^k.
        let mut fk_e = vec![e.clone()];
        for _ in 1..terms {
            let next = &flow * fk_e.last().expect("non-empty");
            fk_e.push(next);
        }
        let mut rows = Vec::with_capacity((m + 1) * terms * p * d);
        let mut cols = Vec::with_capacity((m + 1) * terms * d * p);
        let mut inter = Vec::with_capacity((m + 1) * terms * p * p);
        for t in &full {
            let mut r = &l * t;
            for (k, fke) in fk_e.iter().enumerate() {
                if k > 0 {
                    r = &r * &flow;
                }
                rows.extend(r.transpose().iter()); // row-major p × d
                let c = t * fke;
                cols.extend(c.transpose().iter()); // row-major d × p
                let g = &l * &c;
                inter.extend(g.transpose().iter());
            }
        }
        Ok(Self {
            d,
            p,
            sigma,
            m,
            terms,
            phi,
            inv_factorial,
            rows,
            cols,
            inter,
            full,
            flow,
            jump_components,
        })
    }

    /// (sub-grid index, remainder) of a delay in [0, h].
    #[inline(always)]
    fn split(&self, tau: f64) -> (usize, f64) {
        let j = ((tau / self.sigma).floor() as usize).min(self.m);
        (j, (tau - j as f64 * self.sigma).max(0.0))
    }

    /// r^k / k! for k < terms, into a stack buffer.
    #[inline(always)]
    fn coefficients(&self, r: f64, c: &mut [f64; MAX_TERMS]) {
        let mut pow = 1.0;
        for (ck, inv) in c.iter_mut().zip(&self.inv_factorial) {
            *ck = pow * inv;
            pow *= r;
        }
    }

    /// out += (L e^{Fτ}) s   (p values)
    #[inline(always)]
    fn rows_times(&self, tau: f64, s: &[f64], out: &mut [f64]) {
        let (j, r) = self.split(tau);
        let (p, d) = (self.p, self.d);
        let mut c = [0.0; MAX_TERMS];
        self.coefficients(r, &mut c);
        let block = &self.rows[j * self.terms * p * d..(j + 1) * self.terms * p * d];
        for (a, o) in out.iter_mut().enumerate().take(p) {
            let mut acc = 0.0;
            for (k, ck) in c.iter().enumerate().take(self.terms) {
                let row = &block[(k * p + a) * d..(k * p + a + 1) * d];
                let dot: f64 = row.iter().zip(s).map(|(x, y)| x * y).sum();
                acc += ck * dot;
            }
            *o += acc;
        }
    }

    /// The combined column block Σ_k r^k/k! C[j][k] = e^{Fσ} E (d × p, row-major) into `out`.
    #[inline(always)]
    fn cols_at(&self, sigma: f64, out: &mut [f64]) {
        let (j, r) = self.split(sigma);
        let (p, d) = (self.p, self.d);
        let mut c = [0.0; MAX_TERMS];
        self.coefficients(r, &mut c);
        let block = &self.cols[j * self.terms * d * p..(j + 1) * self.terms * d * p];
        out.fill(0.0);
        for (k, ck) in c.iter().enumerate().take(self.terms) {
            let part = &block[k * d * p..(k + 1) * d * p];
            for (o, x) in out.iter_mut().zip(part) {
                *o += ck * x;
            }
        }
    }

    /// out += (e^{Fσ} E) Δ   (d values)
    #[inline(always)]
    fn cols_times(&self, sigma: f64, delta: &[f64], out: &mut [f64], scratch: &mut [f64]) {
        self.cols_at(sigma, scratch);
        let p = self.p;
        for (i, o) in out.iter_mut().enumerate() {
            *o += scratch[i * p..(i + 1) * p]
                .iter()
                .zip(delta)
                .map(|(x, y)| x * y)
                .sum::<f64>();
        }
    }

    /// out += (L e^{Fσ} E) Δ   (p values)
    #[inline(always)]
    fn inter_times(&self, sigma: f64, delta: &[f64], out: &mut [f64]) {
        let (j, r) = self.split(sigma);
        let p = self.p;
        let mut c = [0.0; MAX_TERMS];
        self.coefficients(r, &mut c);
        for (k, ck) in c.iter().enumerate().take(self.terms) {
            let base = (j * self.terms + k) * p * p;
            for (a, o) in out.iter_mut().enumerate() {
                let row = &self.inter[base + a * p..base + (a + 1) * p];
                *o += ck * row.iter().zip(delta).map(|(x, y)| x * y).sum::<f64>();
            }
        }
    }

    /// e^{Fτ} s for a full state (displayed paths only).
    fn full_times(&self, tau: f64, s: &DVector<f64>) -> DVector<f64> {
        let (j, r) = self.split(tau);
        let mut acc = s.clone();
        let mut term = s.clone();
        for k in 1..self.terms {
            term = &self.flow * &term * (r / k as f64);
            acc += &term;
        }
        &self.full[j] * acc
    }
}

/// The batch step out = Φ s over [`LANES`] lanes (`FMA`: fused multiply-adds).
#[inline(always)]
fn step_batch<const FMA: bool>(phi: &SparseRows, s: &[f64], out: &mut [f64]) {
    for (i, row) in phi.0.iter().enumerate() {
        let o: &mut [f64; LANES] = (&mut out[i * LANES..(i + 1) * LANES])
            .try_into()
            .expect("lane block");
        sparse_row_times::<FMA>(row, s, o);
    }
}

#[inline(always)]
fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// acc[l] = Σ_rows (row · s_l)² over the lanes (a squared norm of a linear read-out).
#[inline(always)]
fn squared_norm_batch<const FMA: bool>(rows: &SparseRows, s: &[f64], acc: &mut [f64; LANES]) {
    *acc = [0.0; LANES];
    let mut y = [0.0; LANES];
    for row in &rows.0 {
        sparse_row_times::<FMA>(row, s, &mut y);
        for l in 0..LANES {
            acc[l] = madd::<FMA>(y[l], y[l], acc[l]);
        }
    }
}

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
    pub events: &'a [Vec<SampleEvent>],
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
    pub y_p: Vec<Vec<f64>>,
    pub y_w: Vec<Vec<f64>>,
    pub u: Vec<Vec<f64>>,
    pub x_p: Vec<Vec<f64>>,
    /// The full state just before and after each sample.
    pub jumps: Vec<JumpRecord>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct JumpRecord {
    pub time: f64,
    pub before: Vec<f64>,
    pub after: Vec<f64>,
    /// y_p(t_k) as sampled (with noise).
    pub measured_y_p: Vec<f64>,
}

/// e_p of every path on the grid, kept in the engine's batches: batch b holds paths
/// b·LANES.. as [time][lane][component].
#[derive(Clone, Debug)]
pub struct EpSamples {
    batches: Vec<Vec<f64>>,
    paths: usize,
    steps: usize,
    p: usize,
}

impl EpSamples {
    /// e_p component `r` of every path at grid time `t`, in path order, into `out`.
    pub fn at(&self, t: usize, r: usize, out: &mut Vec<f64>) {
        out.clear();
        for (b, batch) in self.batches.iter().enumerate() {
            let count = LANES.min(self.paths - b * LANES);
            let base = t * count * self.p;
            out.extend((0..count).map(|l| batch[base + l * self.p + r]));
        }
    }
}

/// Raw per-path output of the engine.
#[derive(Clone, Debug)]
pub struct EngineOutput {
    pub e_p: EpSamples,
    /// Σ over paths of each squared norm, per time (in path order).
    pub squared_norm_sums: Vec<Vec<f64>>,
    pub displayed: Vec<DisplayedPath>,
}

struct Readouts {
    error: SparseRows,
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
    (m * s).iter().copied().collect()
}

/// One lane's jump at a sample: (delay τ into the step, Δ).
struct PendingJump {
    lane: usize,
    tau: f64,
    delta: [f64; MAX_OUTPUTS],
}

/// Most regulated outputs p (scenario limit).
const MAX_OUTPUTS: usize = crate::scenario::LIMITS.outputs;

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

/// y[l] = row · s_l over the lanes. The sum runs in a local accumulator (registers), not in
/// `y`, which may be the batch's state in memory.
#[inline(always)]
fn sparse_row_times<const FMA: bool>(row: &[(usize, f64)], s: &[f64], y: &mut [f64; LANES]) {
    let mut acc = [0.0; LANES];
    for &(j, v) in row {
        let x: &[f64; LANES] = (&s[j * LANES..(j + 1) * LANES])
            .try_into()
            .expect("lane block");
        for l in 0..LANES {
            acc[l] = madd::<FMA>(v, x[l], acc[l]);
        }
    }
    *y = acc;
}

/// The instruction sets the batch kernels can be compiled for (x86-64).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// Plain multiply and add (SSE2 on x86-64, SIMD128 on wasm32).
    Generic,
    /// AVX2 with fused multiply-adds.
    Avx2,
    /// AVX-512 with fused multiply-adds.
    Avx512,
}

/// The best level the CPU supports, capped by the environment variable `SPORADIC_SIMD`
/// (`generic`, `avx2`, `avx512`): for benchmarks, and for results free of fused
/// multiply-adds (`generic`), which then agree with other machines to the last bit.
pub fn simd_level() -> SimdLevel {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static LEVEL: OnceLock<SimdLevel> = OnceLock::new();
        *LEVEL.get_or_init(|| {
            let fma = std::arch::is_x86_feature_detected!("fma");
            let best = if fma && std::arch::is_x86_feature_detected!("avx512f") {
                SimdLevel::Avx512
            } else if fma && std::arch::is_x86_feature_detected!("avx2") {
                SimdLevel::Avx2
            } else {
                SimdLevel::Generic
            };
            let cap = match std::env::var("SPORADIC_SIMD").as_deref() {
                Ok("generic") => SimdLevel::Generic,
                Ok("avx2") => SimdLevel::Avx2,
                _ => SimdLevel::Avx512,
            };
            best.min(cap)
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        SimdLevel::Generic
    }
}

/// Simulates one batch, compiled for the best instruction set the CPU has (the arithmetic
/// differs only by fused multiply-adds; the batch partition never depends on it).
fn run_batch(
    req: &EngineRequest<'_>,
    prop: &Propagator,
    out: &Readouts,
    norms: &[SparseRows],
    first: usize,
    count: usize,
) -> EngineOutput {
    #[cfg(target_arch = "x86_64")]
    {
        let level = simd_level();
        if level >= SimdLevel::Avx512 {
            // SAFETY: `simd_level` checked that the CPU has the features.
            return unsafe { run_batch_avx512(req, prop, out, norms, first, count) };
        }
        if level >= SimdLevel::Avx2 {
            // SAFETY: as above.
            return unsafe { run_batch_avx2(req, prop, out, norms, first, count) };
        }
    }
    run_batch_impl::<false>(req, prop, out, norms, first, count)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn run_batch_avx512(
    req: &EngineRequest<'_>,
    prop: &Propagator,
    out: &Readouts,
    norms: &[SparseRows],
    first: usize,
    count: usize,
) -> EngineOutput {
    run_batch_impl::<true>(req, prop, out, norms, first, count)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_batch_avx2(
    req: &EngineRequest<'_>,
    prop: &Propagator,
    out: &Readouts,
    norms: &[SparseRows],
    first: usize,
    count: usize,
) -> EngineOutput {
    run_batch_impl::<true>(req, prop, out, norms, first, count)
}

/// Simulates one batch of paths `first..first + count` (count ≤ LANES).
#[inline(always)]
fn run_batch_impl<const FMA: bool>(
    req: &EngineRequest<'_>,
    prop: &Propagator,
    out: &Readouts,
    norms: &[SparseRows],
    first: usize,
    count: usize,
) -> EngineOutput {
    let (d, p, steps, h) = (prop.d, prop.p, req.steps, req.step);
    let mut s = vec![0.0; d * LANES];
    let mut next = vec![0.0; d * LANES];
    for i in 0..d {
        s[i * LANES..i * LANES + count].fill(req.initial_state[i]);
    }
    // e_p of the batch as [time][lane][component], transposed to path order at the end.
    let stride = count * p;
    let mut e_p_time = vec![0.0; (steps + 1) * stride];
    let mut norm_time = vec![0.0; (steps + 1) * norms.len()];
    let recorder = Recorder {
        out,
        norms,
        count,
        p,
    };
    let mut cursor = vec![0usize; count];
    let displayed_here: Vec<usize> = (0..count).filter(|&l| first + l < req.displayed).collect();
    let mut displayed: Vec<DisplayedPath> = displayed_here
        .iter()
        .map(|&l| DisplayedPath {
            index: first + l,
            sample_times: req.events[first + l].iter().map(|e| e.time).collect(),
            e_p: Vec::with_capacity(steps + 1),
            y_p: Vec::with_capacity(steps + 1),
            y_w: Vec::with_capacity(steps + 1),
            u: Vec::with_capacity(steps + 1),
            x_p: Vec::with_capacity(steps + 1),
            jumps: Vec::new(),
        })
        .collect();
    let record_displayed = |s: &[f64], displayed: &mut [DisplayedPath]| {
        for (dp, &l) in displayed.iter_mut().zip(&displayed_here) {
            let col = DVector::from_fn(d, |i, _| s[i * LANES + l]);
            let y_p = rows_of_vec(&out.y_p, &col);
            let y_w = rows_of_vec(&out.y_w, &col);
            dp.e_p
                .push(y_p.iter().zip(&y_w).map(|(a, b)| a - b).collect());
            dp.y_p.push(y_p);
            dp.y_w.push(y_w);
            dp.u.push(rows_of_vec(&out.u, &col));
            dp.x_p.push(rows_of_vec(&out.x_p, &col));
        }
    };
    recorder.record::<FMA>(&s, &mut e_p_time[..stride], &mut norm_time[..norms.len()]);
    record_displayed(&s, &mut displayed);
    let mut column = vec![0.0; d];
    let mut correction = vec![0.0; d];
    let mut scratch = vec![0.0; d * p];
    let mut pending: Vec<PendingJump> = Vec::new();
    for j in 0..steps {
        let t0 = j as f64 * h;
        let t1 = if j + 1 == steps {
            req.horizon
        } else {
            (j + 1) as f64 * h
        };
        // Samples in (t0, t1]: their jumps Δ_i, computed from s(t0) before the batch step.
        pending.clear();
        for l in 0..count {
            let events = &req.events[first + l];
            let start = cursor[l];
            let mut end = start;
            while end < events.len() && events[end].time <= t1 {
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
            for ev in &events[start..end] {
                let tau = (ev.time - t0).clamp(0.0, h);
                let mut delta = [0.0; MAX_OUTPUTS];
                prop.rows_times(tau, &column, &mut delta[..p]);
                for earlier in &pending[first_pending..] {
                    prop.inter_times(tau - earlier.tau, &earlier.delta[..p], &mut delta[..p]);
                }
                // Only displayed paths need the full state at the sample.
                if let Some(k) = displayed_here.iter().position(|&x| x == l) {
                    let mut before = prop.full_times(tau, &DVector::from_column_slice(&column));
                    for earlier in &pending[first_pending..] {
                        let mut add = vec![0.0; d];
                        prop.cols_times(
                            tau - earlier.tau,
                            &earlier.delta[..p],
                            &mut add,
                            &mut scratch,
                        );
                        before += DVector::from_vec(add);
                    }
                    let mut after = before.clone();
                    for (r, &comp) in prop.jump_components.iter().enumerate() {
                        after[comp] += delta[r] + ev.noise[r];
                    }
                    let y = rows_of_vec(&out.y_p, &before);
                    displayed[k].jumps.push(JumpRecord {
                        time: ev.time,
                        before: before.iter().copied().collect(),
                        after: after.iter().copied().collect(),
                        measured_y_p: y.iter().zip(&ev.noise).map(|(a, b)| a + b).collect(),
                    });
                }
                for (dv, nv) in delta.iter_mut().zip(&ev.noise) {
                    *dv += nv;
                }
                pending.push(PendingJump {
                    lane: l,
                    tau,
                    delta,
                });
            }
        }
        step_batch::<FMA>(&prop.phi, &s, &mut next);
        let mut i = 0;
        while i < pending.len() {
            let lane = pending[i].lane;
            correction.fill(0.0);
            while i < pending.len() && pending[i].lane == lane {
                prop.cols_times(
                    h - pending[i].tau,
                    &pending[i].delta[..p],
                    &mut correction,
                    &mut scratch,
                );
                i += 1;
            }
            for (r, c) in correction.iter().enumerate() {
                next[r * LANES + lane] += c;
            }
        }
        std::mem::swap(&mut s, &mut next);
        let k = j + 1;
        recorder.record::<FMA>(
            &s,
            &mut e_p_time[k * stride..(k + 1) * stride],
            &mut norm_time[k * norms.len()..(k + 1) * norms.len()],
        );
        record_displayed(&s, &mut displayed);
    }
    let squared_norm_sums = (0..norms.len())
        .map(|k| {
            (0..=steps)
                .map(|t| norm_time[t * norms.len() + k])
                .collect()
        })
        .collect();
    let e_p = EpSamples {
        batches: vec![e_p_time],
        paths: count,
        steps,
        p,
    };
    EngineOutput {
        e_p,
        squared_norm_sums,
        displayed,
    }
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
    let batches = req.paths.div_ceil(LANES);
    let mut done = 0usize;
    let results = crate::parallel::map_indexed(
        batches,
        threads,
        |b| {
            cancel.check()?;
            let first = b * LANES;
            let count = LANES.min(req.paths - first);
            Ok(run_batch(req, &prop, &out, &norms, first, count))
        },
        &mut |_, _: &Result<EngineOutput>| {
            done += 1;
            progress(Progress {
                fraction: done as f64 / batches as f64,
                message: format!(
                    "{label}: {} of {} paths",
                    (done * LANES).min(req.paths),
                    req.paths
                ),
            });
        },
    );
    let mut e_p = EpSamples {
        batches: Vec::with_capacity(batches),
        paths: req.paths,
        steps: req.steps,
        p: prop.p,
    };
    let mut sums = vec![vec![0.0; req.steps + 1]; norms.len()];
    let mut displayed = Vec::new();
    for r in results {
        let r = r?;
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

/// Per-time statistics of e_p over the paths.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PathStatistics {
    /// [time][component]
    pub mean_e_p: Vec<Vec<f64>>,
    /// Standard error of the mean, [time][component].
    pub stderr_e_p: Vec<Vec<f64>>,
    pub quantiles: Quantiles,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Quantiles {
    pub p05: Vec<Vec<f64>>,
    pub p50: Vec<Vec<f64>>,
    pub p95: Vec<Vec<f64>>,
}

/// Quantile of sorted data by linear interpolation (Hyndman–Fan type 7).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

pub fn statistics(e_p: &EpSamples) -> PathStatistics {
    let (paths, steps, p) = (e_p.paths, e_p.steps, e_p.p);
    let n = paths as f64;
    let mut mean = Vec::with_capacity(steps + 1);
    let mut stderr = Vec::with_capacity(steps + 1);
    let (mut q05, mut q50, mut q95) = (Vec::new(), Vec::new(), Vec::new());
    let mut values = Vec::with_capacity(paths);
    for t in 0..=steps {
        let (mut m_row, mut s_row, mut a, mut b, mut c) = (vec![], vec![], vec![], vec![], vec![]);
        for r in 0..p {
            e_p.at(t, r, &mut values);
            let m: f64 = values.iter().sum::<f64>() / n;
            let var = if paths > 1 {
                values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0)
            } else {
                0.0
            };
            m_row.push(m);
            s_row.push((var / n).sqrt());
            values.sort_by(f64::total_cmp);
            a.push(quantile(&values, 0.05));
            b.push(quantile(&values, 0.50));
            c.push(quantile(&values, 0.95));
        }
        mean.push(m_row);
        stderr.push(s_row);
        q05.push(a);
        q50.push(b);
        q95.push(c);
    }
    PathStatistics {
        mean_e_p: mean,
        stderr_e_p: stderr,
        quantiles: Quantiles {
            p05: q05,
            p50: q50,
            p95: q95,
        },
    }
}

/// Inter-sample gaps over all paths (intervals between consecutive samples, the first from
/// t = 0; the censored stretch after the last sample is not a gap).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GapHistogram {
    pub bin_width: f64,
    pub counts: Vec<usize>,
    pub mean_gap: f64,
    pub max_gap: f64,
    pub samples: usize,
}

pub fn gap_histogram(events: &[Vec<SampleEvent>], bins: usize) -> GapHistogram {
    let mut gaps = Vec::new();
    for path in events {
        let mut last = 0.0;
        for e in path {
            gaps.push(e.time - last);
            last = e.time;
        }
    }
    let max_gap = gaps.iter().copied().fold(0.0, f64::max);
    let bin_width = if max_gap > 0.0 {
        max_gap / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0; bins];
    for g in &gaps {
        let k = ((g / bin_width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let mean_gap = if gaps.is_empty() {
        f64::NAN
    } else {
        gaps.iter().sum::<f64>() / gaps.len() as f64
    };
    GapHistogram {
        bin_width,
        counts,
        mean_gap,
        max_gap,
        samples: gaps.len(),
    }
}

/// Draws the events of every path (each from its own stream).
pub fn draw_events(
    process: &SamplingProcess,
    horizon: f64,
    noise: f64,
    p: usize,
    paths: usize,
    seed: u64,
) -> Vec<Vec<SampleEvent>> {
    (0..paths)
        .map(|k| {
            path_events(
                process,
                horizon,
                noise,
                p,
                &mut PathRng::new(seed, k as u64),
            )
        })
        .collect()
}

// ------------------------------------------------------------------------------------------
// The simulation job: scenario in, statistics out
// ------------------------------------------------------------------------------------------

/// Flags that override the scenario's `simulation` object (the CLI's and the app's knobs).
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
    pub process: Option<crate::scenario::ProcessKind>,
    #[serde(default)]
    pub shape: Option<f64>,
    #[serde(default)]
    pub baseline: Option<crate::scenario::Baseline>,
    #[serde(default)]
    pub threads: Option<usize>,
    /// How many paths' full trajectories to return (default 5).
    #[serde(default)]
    pub displayed_paths: Option<usize>,
}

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
}

/// The CLI's `simulate` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SimulationReport {
    pub time: Vec<f64>,
    #[serde(flatten)]
    pub observer: FrontEndReport,
    /// Monte-Carlo E‖χ̃(t)‖².
    pub ms_chi_tilde_mc: Option<Vec<f64>>,
    /// Exact E‖χ̃(t)‖² (MATH.md §7), Poisson sampling and matching plant only.
    pub ms_chi_tilde_exact: Option<Vec<f64>>,
    /// Monte-Carlo and exact E‖x̃(t)‖², x̃ = (x̃_α, χ̃).
    pub ms_x_tilde_mc: Option<Vec<f64>>,
    pub ms_x_tilde_exact: Option<Vec<f64>>,
    /// The LMI certificate cond(P) e^{−γt} ‖χ̃(0)‖² [eq:27a] (for a synthesized observer).
    pub certificate_bound: Option<Vec<f64>>,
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
    pub q: crate::scenario::Rows,
    #[serde(rename = "W")]
    pub w: crate::scenario::Rows,
    /// Exact mean-square rate of the observer used (Poisson at λ).
    pub ms_decay_rate: f64,
    pub baseline: Option<FrontEndReport>,
    pub notes: Vec<String>,
}

/// The settings of one run after validation.
struct RunSettings {
    horizon: f64,
    step: f64,
    steps: usize,
    paths: usize,
    seed: u64,
    process: SamplingProcess,
    baseline: bool,
    noise: f64,
    displayed: usize,
    threads: usize,
    x_p0: DVector<f64>,
    w0: DVector<f64>,
    true_plant: Option<crate::scenario::Plant>,
}

fn settings(
    scenario: &crate::scenario::Scenario,
    model: &crate::scenario::Model,
    o: &SimulationOverrides,
) -> Result<RunSettings> {
    use crate::scenario::{Baseline, ProcessSpec, positive, validate_plant, vector};
    let invalid = |field: &str, message: String| CoreError::Invalid {
        field: field.into(),
        message,
    };
    let spec = scenario.simulation.clone().unwrap_or_default();
    let horizon = positive(
        "simulation.horizon (--horizon)",
        o.horizon.unwrap_or(spec.horizon),
    )?;
    let step = positive("simulation.step (--step)", o.step.unwrap_or(spec.step))?;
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
            "simulation.paths (--paths)",
            format!("must be in 1..={MAX_PATHS}, got {paths}"),
        ));
    }
    let p = model.dims.outputs;
    if paths.saturating_mul(steps + 1).saturating_mul(p) > MAX_STORED_VALUES {
        return Err(invalid(
            "simulation.paths (--paths)",
            format!(
                "{paths} paths × {} times × {p} outputs exceed the limit of {MAX_STORED_VALUES} stored values; use fewer paths or a coarser step",
                steps + 1
            ),
        ));
    }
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
    let process = SamplingProcess::from_spec(&process_spec, model.sampling_rate)?;
    let noise = spec.measurement_noise.unwrap_or(0.0);
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(invalid(
            "simulation.measurement_noise",
            format!("must be a finite number ≥ 0, got {noise}"),
        ));
    }
    let displayed = o
        .displayed_paths
        .unwrap_or(5)
        .min(MAX_DISPLAYED_PATHS)
        .min(paths);
    let threads = o.threads.unwrap_or_else(crate::parallel::default_threads);
    if threads == 0 {
        return Err(invalid("--threads", "must be ≥ 1".into()));
    }
    let (np, q) = (model.dims.plant_states, model.dims.exosystem_states);
    let init = spec.initial.clone();
    let x_p0 = match init.as_ref().and_then(|i| i.x_p.as_ref()) {
        Some(v) => vector("simulation.initial.x_p", v, np, "n_p")?,
        None => DVector::zeros(np),
    };
    let w0 = match init.as_ref().and_then(|i| i.w.as_ref()) {
        Some(v) => vector("simulation.initial.w", v, q, "q")?,
        None => DVector::zeros(q),
    };
    let true_plant = match &spec.true_plant {
        None => None,
        Some(tp) => {
            let (plant, dims) = validate_plant("simulation.true_plant", tp, q)?;
            if dims != model.dims {
                return Err(CoreError::Shape {
                    field: "simulation.true_plant".into(),
                    expected: format!(
                        "the dimensions of plant (n_p = {np}, m = {}, p = {p})",
                        model.dims.inputs
                    ),
                    got: format!(
                        "n_p = {}, m = {}, p = {}",
                        dims.plant_states, dims.inputs, dims.outputs
                    ),
                });
            }
            Some(plant)
        }
    };
    let baseline = o.baseline.unwrap_or(spec.baseline) == Baseline::Zoh;
    Ok(RunSettings {
        horizon,
        step,
        steps,
        paths,
        seed: o.seed.unwrap_or(spec.seed),
        process,
        baseline,
        noise,
        displayed,
        threads,
        x_p0,
        w0,
        true_plant,
    })
}

/// Runs the Monte-Carlo of a scenario (its observer, or one synthesized at its (λ, γ)).
pub fn simulate(
    scenario: &crate::scenario::Scenario,
    overrides: &SimulationOverrides,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<SimulationReport> {
    use crate::closed_loop::{FrontEnd, closed_loop};
    use crate::moments::{exact_rates, exact_trajectories, mean_trajectory};
    let (model, design) = crate::job::prepare(scenario)?;
    let run = settings(scenario, &model, overrides)?;
    let p = model.dims.outputs;
    // The observer: given, or synthesized (and certified) at the scenario's (λ, γ).
    let (q, w, source, certificate) = match &model.observer {
        Some((q, w)) => (q.clone(), w.clone(), "given", None),
        None => {
            let gamma = model.decay_rate.ok_or_else(|| CoreError::Invalid {
                field: "synthesis.decay_rate".into(),
                message: "simulate needs an observer: give observer {Q, W}, or γ to synthesize one"
                    .into(),
            })?;
            progress(Progress {
                fraction: 0.0,
                message: "synthesizing the observer".into(),
            });
            let r =
                crate::synthesis::synthesize(&design, model.sampling_rate, gamma, model.margin)?;
            let Some((q, w)) = r.observer().filter(|_| r.feasible) else {
                return Err(CoreError::Design(format!(
                    "LMI (23) is infeasible at λ = {}, γ = {gamma}: no observer to simulate",
                    model.sampling_rate
                )));
            };
            let cond = r.certificate.as_ref().map(|c| (c.condition_number, gamma));
            (q, w, "synthesized", cond)
        }
    };
    let plant = run
        .true_plant
        .clone()
        .unwrap_or_else(|| design.plant.clone());
    let mismatch = run.true_plant.is_some();
    let cl = closed_loop(&design, Some((&q, &w)), &plant, FrontEnd::Observer)?;
    let s0 = cl.initial_state(&run.x_p0, &run.w0);
    let events = draw_events(&run.process, run.horizon, run.noise, p, run.paths, run.seed);
    let mut squared_norms = Vec::new();
    if let (Some(tchi), Some(talpha)) = (&cl.chi_tilde, &cl.x_alpha_tilde) {
        squared_norms.push(("chi_tilde", tchi.clone()));
        squared_norms.push(("x_alpha_tilde", talpha.clone()));
    }
    let request = EngineRequest {
        closed_loop: &cl,
        initial_state: s0.clone(),
        horizon: run.horizon,
        step: run.step,
        steps: run.steps,
        paths: run.paths,
        events: &events,
        displayed: run.displayed,
        squared_norms,
    };
    let observed = run_engine(&request, run.threads, cancel, progress, "hybrid observer")?;
    let theory = run.process.is_theory();
    let n = run.paths as f64;
    let mc = |k: usize| {
        observed
            .squared_norm_sums
            .get(k)
            .map(|v| v.iter().map(|x| x / n).collect::<Vec<f64>>())
    };
    let ms_chi_tilde_mc = mc(0);
    // ‖x̃‖² = ‖x̃_α‖² + ‖χ̃‖².
    let ms_x_tilde_mc = match (mc(0), mc(1)) {
        (Some(c), Some(a)) => Some(c.iter().zip(&a).map(|(x, y)| x + y).collect()),
        _ => None,
    };
    let rate = model.sampling_rate;
    let exact_mean = |c: &ClosedLoop, s0: &DVector<f64>| -> Result<Option<Vec<Vec<f64>>>> {
        if !theory {
            return Ok(None);
        }
        let means = mean_trajectory(&c.flow, &c.jump, rate, s0, run.step, run.steps)?;
        Ok(Some(
            means
                .iter()
                .map(|s| (&c.error_output * s).iter().copied().collect())
                .collect(),
        ))
    };
    let (ms_chi_tilde_exact, ms_x_tilde_exact) = if theory && !mismatch {
        let t = exact_trajectories(&design, &q, &w, &cl, true, &s0, run.step, run.steps)?;
        (t.ms_chi_tilde, t.ms_full_state)
    } else {
        (None, None)
    };
    let time: Vec<f64> = (0..=run.steps)
        .map(|k| {
            if k == run.steps {
                run.horizon
            } else {
                k as f64 * run.step
            }
        })
        .collect();
    let certificate_bound = match (certificate, &cl.chi_tilde, theory && !mismatch) {
        (Some((cond, gamma)), Some(tchi), true) => {
            let chi0 = (tchi * &s0).norm_squared();
            Some(
                time.iter()
                    .map(|t| cond * (-gamma * t).exp() * chi0)
                    .collect(),
            )
        }
        _ => None,
    };
    let observer = FrontEndReport {
        front_end: "hybrid observer".into(),
        statistics: statistics(&observed.e_p),
        exact_mean_e_p: exact_mean(&cl, &s0)?,
        displayed: observed.displayed,
    };
    let baseline = if run.baseline {
        let zoh = closed_loop(&design, None, &plant, FrontEnd::ZeroOrderHold)?;
        let z0 = zoh.initial_state(&run.x_p0, &run.w0);
        let req = EngineRequest {
            closed_loop: &zoh,
            initial_state: z0.clone(),
            horizon: run.horizon,
            step: run.step,
            steps: run.steps,
            paths: run.paths,
            events: &events,
            displayed: run.displayed,
            squared_norms: Vec::new(),
        };
        let out = run_engine(&req, run.threads, cancel, progress, "zero-order hold")?;
        Some(FrontEndReport {
            front_end: "zero-order hold".into(),
            statistics: statistics(&out.e_p),
            exact_mean_e_p: exact_mean(&zoh, &z0)?,
            displayed: out.displayed,
        })
    } else {
        None
    };
    let gaps = gap_histogram(&events, 40);
    let mut notes = vec![
        "The Monte-Carlo second moment E‖χ̃‖² is dominated by rare long inter-sample gaps and converges slowly in the number of paths; the exact value is the one to trust.".to_string(),
    ];
    if !theory {
        notes.push(format!("Sampling process {} is outside the theory (Poisson): the LMI certificate and the exact moments do not apply; exact_* outputs are null.", run.process.name()));
    }
    if mismatch {
        notes.push("The simulated plant differs from the design model (simulation.true_plant): the exact mean still holds, the second moments of χ̃ and x̃ are not exact.".to_string());
    }
    if run.noise > 0.0 {
        notes.push(format!("Measurement noise of standard deviation {} on each sampled y_p: it does not change the mean; it adds a floor to the second moments.", run.noise));
    }
    Ok(SimulationReport {
        time,
        observer,
        ms_chi_tilde_mc,
        ms_chi_tilde_exact,
        ms_x_tilde_mc,
        ms_x_tilde_exact,
        certificate_bound,
        sample_times: events
            .first()
            .map(|e| e.iter().map(|x| x.time).collect())
            .unwrap_or_default(),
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
        observer_source: source.into(),
        q: crate::scenario::rows_of(&q),
        w: crate::scenario::rows_of(&w),
        ms_decay_rate: exact_rates(&design, &q, &w, rate)?.ms_decay_rate,
        baseline,
        notes,
    })
}
