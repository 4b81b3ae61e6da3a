//! Event tables of the exact engine: for a closed loop s' = F s with jumps s⁺ = s + E (L s + v),
//! the p rows L e^{Fτ} and the p columns e^{Fσ} E at any delay inside a grid step, from
//! tables on a sub-grid σ_j = j h/M (one `expm` every 64 entries, products in between) times
//! a Taylor series in the remainder r < h/M. M is chosen so that ‖F‖ h/M ≤ 1/4, and enough
//! terms that the truncation is below 1e-20 relative: exact to rounding at O(K p d) per event.

use nalgebra::{DMatrix, DVector};

use crate::closed_loop::ClosedLoop;
use crate::error::{CoreError, Result};
use crate::linalg::{expm, norm1};

/// Most Taylor terms of the event tables (θ ≤ 1/4 needs about 15).
const MAX_TERMS: usize = 40;

/// Most numbers the event tables may hold (160 MB).
const MAX_TABLE_ENTRIES: usize = 20_000_000;

/// Sparse rows of a matrix (exact zeros dropped).
#[derive(Clone, Debug)]
pub(crate) struct SparseRows(pub(crate) Vec<Vec<(usize, f64)>>);

impl SparseRows {
    pub(crate) fn of(m: &DMatrix<f64>) -> Self {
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
pub(crate) struct Propagator {
    pub(crate) d: usize,
    pub(crate) p: usize,
    /// Sub-grid spacing σ = h / M.
    pub(crate) sigma: f64,
    pub(crate) m: usize,
    pub(crate) terms: usize,
    pub(crate) phi: SparseRows,
    /// 1/k!
    pub(crate) inv_factorial: Vec<f64>,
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
    pub(crate) jump_components: Vec<usize>,
}

/// The sub-grid size M of the event tables for grid step h, refusing a step too stiff for
/// the closed loop or tables too big for a browser tab: cheap, checked before any work.
pub(crate) fn sub_grid(cl: &ClosedLoop, h: f64) -> Result<usize> {
    let (d, p) = (cl.layout.dim, cl.layout.chi2.len());
    let theta = norm1(&cl.flow) * h;
    let m = if theta <= 0.25 {
        1
    } else {
        (theta / 0.25).log2().ceil().exp2() as usize
    };
    if m > 1 << 14 {
        return Err(CoreError::invalid(
            "simulation.step",
            format!("‖F_cl‖·h = {theta:.3e} is too stiff for this step; use a smaller step"),
        ));
    }
    // The tables hold (M + 1)(d² + K p (2d + p)) numbers; refuse what would not fit in a
    // browser tab rather than run out of memory.
    let entries = (m + 1) * (d * d + 2 * MAX_TERMS.min(20) * p * d + 20 * p * p);
    if entries > MAX_TABLE_ENTRIES {
        return Err(CoreError::invalid(
            "simulation.step",
            format!(
                "the closed loop is too stiff for this step (‖F_cl‖·h = {theta:.3e}: the event tables would need {} MB); use a smaller step",
                entries * 8 / 1_000_000
            ),
        ));
    }
    Ok(m)
}

impl Propagator {
    /// Tables for the closed loop `cl` and grid step `h`.
    pub(crate) fn new(cl: &ClosedLoop, h: f64) -> Result<Self> {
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
        let m = sub_grid(cl, h)?;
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
    pub(crate) fn split(&self, tau: f64) -> (usize, f64) {
        let j = ((tau / self.sigma).floor() as usize).min(self.m);
        (j, (tau - j as f64 * self.sigma).max(0.0))
    }

    /// r^k / k! for k < terms, into a stack buffer.
    #[inline(always)]
    pub(crate) fn coefficients(&self, r: f64, c: &mut [f64; MAX_TERMS]) {
        let mut pow = 1.0;
        for (ck, inv) in c.iter_mut().zip(&self.inv_factorial) {
            *ck = pow * inv;
            pow *= r;
        }
    }

    /// out += (L e^{Fτ}) s   (p values)
    #[inline(always)]
    pub(crate) fn rows_times(&self, tau: f64, s: &[f64], out: &mut [f64]) {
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
    pub(crate) fn cols_at(&self, sigma: f64, out: &mut [f64]) {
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
    pub(crate) fn cols_times(
        &self,
        sigma: f64,
        delta: &[f64],
        out: &mut [f64],
        scratch: &mut [f64],
    ) {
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
    pub(crate) fn inter_times(&self, sigma: f64, delta: &[f64], out: &mut [f64]) {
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
    pub(crate) fn full_times(&self, tau: f64, s: &DVector<f64>) -> DVector<f64> {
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
