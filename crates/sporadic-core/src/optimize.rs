//! The best observer this structure allows (docs/math.md §12): a local maximization of the
//! *exact* mean-square rate of χ̃ over (Q, W) at a given λ and sampling process, starting
//! from the LMI design.
//!
//! - Poisson: r(θ) = −sa(𝓛(θ)) with its exact gradient from the right and left Perron
//!   eigenvectors of 𝓛 (computed by inverse iteration at the eigenvalue the Schur form gives):
//!   ∇_M μ = 2 Ũ V / ⟨u, v⟩, then ∂μ/∂Q = −Z₁ + H2ᵀ Z₂ and ∂μ/∂W = Z₂ with
//!   Z = ∇_M μ [H2ᵀ; I_p].
//! - Other laws: r⋆(θ) of §7b with central finite-difference gradients.
//!
//! BFGS with a weak-Wolfe line search; where it stalls (the top eigenvalue turning multiple,
//! where r is not differentiable), gradient sampling: the minimum-norm element of the convex
//! hull of gradients near the iterate is the search direction, and its norm the stationarity
//! measure. Several restarts; the answer is never worse than the start. A gain bound
//! ‖(Q, W)‖_F ≤ g keeps the search finite (under periodic sampling the rate is unbounded:
//! deadbeat designs exist, 7b.9).

use nalgebra::{DMatrix, DVector};

use crate::cancel::CancelToken;
use crate::design::Design;
use crate::error::{CoreError, Result};
use crate::linalg::{eigenvalues, triangle_len, upper_index};
use crate::moments::{error_flow, jump_reset, second_moment_generator};
use crate::progress::Progress;
use crate::rates::SamplingRate;
use crate::renewal::{DEADBEAT_RADIUS, process_rates};
use crate::scenario::SamplingProcess;

/// How hard to search.
#[derive(Clone, Debug)]
pub struct OptimizeSettings {
    pub process: SamplingProcess,
    /// ‖(Q, W)‖_F at most this (None: 10 × the start's).
    pub gain_bound: Option<f64>,
    /// Perturbed starts beside the LMI design.
    pub restarts: usize,
    /// Rate evaluations in all (each is one eigenproblem under Poisson, a root search else).
    pub max_evaluations: usize,
    pub seed: u64,
}

/// What the search found.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeOutcome {
    pub q: DMatrix<f64>,
    pub w: DMatrix<f64>,
    /// The exact rate of the returned design (None: deadbeat).
    pub rate: Option<f64>,
    pub deadbeat: bool,
    /// The exact rate of the start (the LMI design).
    pub start_rate: f64,
    pub evaluations: usize,
    pub iterations: usize,
    /// The norm of the (sampled) gradient at the answer: near 0 at a stationary point.
    pub stationarity: f64,
    pub gain_bound: f64,
    pub method: String,
}

/// The rate being maximized, and how its gradient is had.
struct Objective<'a> {
    design: &'a Design,
    process: SamplingProcess,
    n: usize,
    p: usize,
    evaluations: usize,
    /// The current search's budget: a Poisson gradient that falls back to differences does
    /// so only within it.
    limit: usize,
    /// A rate above this is deadbeat (periodic): the search stops there.
    cap: f64,
}

fn split(theta: &DVector<f64>, n: usize, p: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let q = DMatrix::from_column_slice(n, p, &theta.as_slice()[..n * p]);
    let w = DMatrix::from_column_slice(p, p, &theta.as_slice()[n * p..]);
    (q, w)
}

fn join(q: &DMatrix<f64>, w: &DMatrix<f64>) -> DVector<f64> {
    DVector::from_iterator(q.len() + w.len(), q.iter().chain(w.iter()).copied())
}

/// Rate evaluations one gradient may take: one with the Poisson eigenvector gradient,
/// 2 dim θ + 1 with central differences (every other process). The budget must afford all of
/// it before a gradient is asked for, so that no search overruns its budget.
pub(crate) fn gradient_evaluations(process: &SamplingProcess, n: usize, p: usize) -> usize {
    match process {
        SamplingProcess::Poisson { .. } => 1,
        _ => 2 * (n * p + p * p) + 1,
    }
}

impl Objective<'_> {
    /// Whether `budget` affords one more rate with its gradient.
    fn affords(&self, budget: usize) -> bool {
        self.evaluations + gradient_evaluations(&self.process, self.n, self.p) <= budget
    }

    /// The exact rate at θ (−∞ where it is unknown or not finite), capped at `cap`.
    fn rate(&mut self, theta: &DVector<f64>) -> Result<f64> {
        self.evaluations += 1;
        let (q, w) = split(theta, self.n, self.p);
        if let SamplingProcess::Poisson { rate } = self.process {
            let m = error_flow(self.design, &q, &w);
            let op = second_moment_generator(&m, &jump_reset(self.n, self.p), SamplingRate(rate));
            return Ok(match crate::linalg::spectral_abscissa(&op) {
                Ok(sa) if sa.is_finite() => -sa,
                _ => f64::NEG_INFINITY,
            });
        }
        // Gains far out (the search may try them) can overflow the flow: such a point has no
        // rate, it is not an error of the search (the fuzz campaign found one, seed 2009777).
        let r = match process_rates(self.design, &q, &w, &self.process) {
            Ok(r) => r,
            Err(CoreError::Numerical(_)) => return Ok(f64::NEG_INFINITY),
            Err(e) => return Err(e),
        };
        Ok(match (r.deadbeat, r.ms_decay_rate) {
            (true, _) => self.cap,
            (false, Some(x)) if x.is_finite() => x.min(self.cap),
            _ => f64::NEG_INFINITY,
        })
    }

    /// The rate and its gradient at θ.
    fn rate_and_gradient(&mut self, theta: &DVector<f64>) -> Result<(f64, DVector<f64>)> {
        if let SamplingProcess::Poisson { rate } = self.process {
            self.evaluations += 1;
            let (q, w) = split(theta, self.n, self.p);
            match poisson_rate_gradient(self.design, &q, &w, rate) {
                Ok(Some((r, dq, dw))) => return Ok((r, join(&dq, &dw))),
                // No simple Perron eigenvalue, or a flow that overflowed: differences below,
                // when the budget affords them (else no rate is known here within the budget,
                // which the search treats as a failed step: it never overruns its budget).
                Ok(None) | Err(CoreError::Numerical(_)) => {}
                Err(e) => return Err(e),
            }
            if self.evaluations + 2 * theta.len() + 1 > self.limit {
                return Ok((f64::NEG_INFINITY, DVector::zeros(theta.len())));
            }
        }
        let r = self.rate(theta)?;
        let mut g = DVector::zeros(theta.len());
        for i in 0..theta.len() {
            let h = 1e-6 * (1.0 + theta[i].abs());
            let mut plus = theta.clone();
            plus[i] += h;
            let mut minus = theta.clone();
            minus[i] -= h;
            let (a, b) = (self.rate(&plus)?, self.rate(&minus)?);
            g[i] = if a.is_finite() && b.is_finite() {
                (a - b) / (2.0 * h)
            } else {
                0.0
            };
        }
        Ok((r, g))
    }
}

/// The symmetric matrix of half-vectorization coordinates (vech entries are the entries).
fn unvech(x: &DVector<f64>, d: usize, halve_off_diagonal: bool) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(d, d);
    for j in 0..d {
        for i in 0..=j {
            let v = x[upper_index(i, j)];
            let v = if i != j && halve_off_diagonal {
                v / 2.0
            } else {
                v
            };
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
    m
}

/// A null vector of (A − μ I) by inverse iteration at a nearby shift.
fn null_vector(a: &DMatrix<f64>, mu: f64) -> Option<DVector<f64>> {
    let d = a.nrows();
    let shift = mu + 1e-9 * (1.0 + mu.abs() + crate::linalg::norm1(a) * 1e-3);
    let lu = (a - DMatrix::<f64>::identity(d, d) * shift).lu();
    let mut x = DVector::from_element(d, 1.0 / (d as f64).sqrt());
    for _ in 0..4 {
        let y = lu.solve(&x)?;
        let norm = y.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        x = y / norm;
    }
    Some(x)
}

/// (r, ∂r/∂Q, ∂r/∂W): an exact rate and its gradient in the observer's gains.
pub type RateGradient = (f64, DMatrix<f64>, DMatrix<f64>);

/// −sa(𝓛) and its gradient in (Q, W) under Poisson sampling at rate λ (docs/math.md §12);
/// None when the top eigenvalue is not (numerically) a simple real one.
pub fn poisson_rate_gradient(
    design: &Design,
    q: &DMatrix<f64>,
    w: &DMatrix<f64>,
    rate: f64,
) -> Result<Option<RateGradient>> {
    let (n, p) = (design.n, design.dims.outputs);
    let d = n + p;
    let m = error_flow(design, q, w);
    let op = second_moment_generator(&m, &jump_reset(n, p), SamplingRate(rate));
    let eig = eigenvalues(&op)?;
    let Some(&(mu, im)) = eig.iter().max_by(|a, b| a.0.total_cmp(&b.0)) else {
        return Ok(None);
    };
    if im.abs() > 1e-9 * (1.0 + mu.abs()) {
        return Ok(None);
    }
    let (Some(v), Some(u)) = (null_vector(&op, mu), null_vector(&op.transpose(), mu)) else {
        return Ok(None);
    };
    let uv = u.dot(&v);
    if uv.abs() < 1e-12 {
        return Ok(None);
    }
    let big_v = unvech(&v, d, false);
    let big_u = unvech(&u, d, true);
    debug_assert_eq!(triangle_len(d), v.len());
    // ∇_M μ = 2 Ũ V / ⟨u, v⟩
    let g = (&big_u * &big_v) * (2.0 / uv);
    let mut stack = DMatrix::zeros(d, p);
    stack
        .view_mut((0, 0), (n, p))
        .copy_from(&design.h2.transpose());
    stack.view_mut((n, 0), (p, p)).fill_with_identity();
    let z = &g * stack;
    let (z1, z2) = (z.rows(0, n).into_owned(), z.rows(n, p).into_owned());
    let dmu_dq = -&z1 + design.h2.transpose() * &z2;
    let dmu_dw = z2;
    Ok(Some((-mu, -dmu_dq, -dmu_dw)))
}

/// A small deterministic generator for the restarts (xorshift64*).
struct Rng(u64);

impl Rng {
    fn normal(&mut self) -> f64 {
        let mut uniform = || {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (uniform(), uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

fn project(theta: &mut DVector<f64>, bound: f64) {
    let norm = theta.norm();
    if norm > bound {
        *theta *= bound / norm;
    }
}

/// The minimum-norm point of the convex hull of `gradients` (Frank–Wolfe on the simplex).
fn min_norm_combination(gradients: &[DVector<f64>]) -> DVector<f64> {
    let mut x = gradients[0].clone();
    for k in 0..200 {
        // The vertex most opposed to x.
        let Some(s) = gradients
            .iter()
            .min_by(|a, b| a.dot(&x).total_cmp(&b.dot(&x)))
        else {
            break;
        };
        let dir = s - &x;
        let dd = dir.norm_squared();
        if dd <= 1e-300 {
            break;
        }
        let t = (-(x.dot(&dir)) / dd).clamp(0.0, 1.0);
        if t == 0.0 && k > 0 {
            break;
        }
        x += dir * t;
    }
    x
}

/// One local search from `start` (maximizing the rate): returns (θ, rate, iterations,
/// stationarity).
fn local_search(
    obj: &mut Objective<'_>,
    start: DVector<f64>,
    bound: f64,
    budget: usize,
    cancel: &CancelToken,
) -> Result<(DVector<f64>, f64, usize, f64)> {
    let dim = start.len();
    let mut x = start;
    project(&mut x, bound);
    obj.limit = budget;
    if !obj.affords(budget) {
        return Ok((x, f64::NEG_INFINITY, 0, f64::INFINITY));
    }
    let (mut r, mut g) = obj.rate_and_gradient(&x)?;
    if !r.is_finite() {
        return Ok((x, r, 0, f64::INFINITY));
    }
    let mut h = DMatrix::<f64>::identity(dim, dim);
    let mut iterations = 0;
    let mut stationarity = g.norm();
    let mut stalls = 0;
    let mut radius = 1e-3 * (1.0 + x.norm());
    while obj.affords(budget) && r < obj.cap {
        cancel.check()?;
        iterations += 1;
        // Ascent direction (we maximize r): d = H g.
        let mut d = &h * &g;
        if d.dot(&g) <= 0.0 {
            h = DMatrix::identity(dim, dim);
            d = g.clone();
        }
        // A first step of at most a tenth of the gains.
        let mut t = (0.1 * (1.0 + x.norm()) / d.norm().max(1e-300)).min(1.0);
        let slope = g.dot(&d);
        let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
        let mut accepted = None;
        for _ in 0..30 {
            if !obj.affords(budget) {
                break;
            }
            let mut trial = &x + &d * t;
            project(&mut trial, bound);
            let (rt, gt) = obj.rate_and_gradient(&trial)?;
            if !(rt.is_finite() && rt >= r + 1e-4 * t * slope) {
                hi = t;
            } else if gt.dot(&d) > 0.9 * slope && hi.is_infinite() && rt < obj.cap {
                // Weak Wolfe: the rate still rises steeply along d: go further.
                lo = t;
                accepted = Some((trial, rt, gt));
            } else {
                accepted = Some((trial, rt, gt));
                break;
            }
            t = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * t
            };
        }
        match accepted {
            Some((xn, rn, gn)) if rn > r => {
                let s = &xn - &x;
                let y = &g - &gn; // gradient of −r
                let sy = s.dot(&y);
                if sy > 1e-12 * s.norm() * y.norm() {
                    let rho = 1.0 / sy;
                    let eye = DMatrix::<f64>::identity(dim, dim);
                    let a = &eye - &s * y.transpose() * rho;
                    h = &a * &h * a.transpose() + &s * s.transpose() * rho;
                }
                let gain = rn - r;
                x = xn;
                r = rn;
                g = gn;
                stationarity = g.norm();
                stalls = if gain < 1e-10 * (1.0 + r.abs()) {
                    stalls + 1
                } else {
                    0
                };
                if stalls >= 3 {
                    break;
                }
            }
            _ => {
                // Gradient sampling around x: the minimum-norm element of nearby gradients.
                let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ (iterations as u64));
                let mut grads = vec![g.clone()];
                for _ in 0..(dim + 1).min(40) {
                    if !obj.affords(budget) {
                        break;
                    }
                    let bump =
                        DVector::from_fn(dim, |_, _| rng.normal()) * (radius / (dim as f64).sqrt());
                    let mut y = &x + bump;
                    project(&mut y, bound);
                    let (ry, gy) = obj.rate_and_gradient(&y)?;
                    if ry.is_finite() {
                        grads.push(gy);
                    }
                }
                let dir = min_norm_combination(&grads);
                stationarity = dir.norm();
                if stationarity < 1e-8 * (1.0 + r.abs()) {
                    if radius < 1e-8 * (1.0 + x.norm()) {
                        break;
                    }
                    radius *= 0.1;
                    continue;
                }
                let mut t = (radius / stationarity).max(1e-12);
                let mut moved = false;
                for _ in 0..20 {
                    if !obj.affords(budget) {
                        break;
                    }
                    let mut trial = &x + &dir * t;
                    project(&mut trial, bound);
                    let (rt, gt) = obj.rate_and_gradient(&trial)?;
                    if rt.is_finite() && rt > r + 1e-6 * t * stationarity * stationarity {
                        x = trial;
                        r = rt;
                        g = gt;
                        moved = true;
                        break;
                    }
                    t *= 0.5;
                }
                h = DMatrix::identity(dim, dim);
                if !moved {
                    radius *= 0.1;
                    if radius < 1e-9 * (1.0 + x.norm()) {
                        break;
                    }
                }
            }
        }
    }
    Ok((x, r, iterations, stationarity))
}

/// Maximizes the exact mean-square rate of χ̃ under `settings.process` from (Q₀, W₀).
pub fn optimize_observer(
    design: &Design,
    q0: &DMatrix<f64>,
    w0: &DMatrix<f64>,
    settings: &OptimizeSettings,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<OptimizeOutcome> {
    let (n, p) = (design.n, design.dims.outputs);
    let rate = settings.process.rate();
    let cap = -2.0 * rate * DEADBEAT_RADIUS.ln();
    let mut obj = Objective {
        design,
        process: settings.process,
        n,
        p,
        evaluations: 0,
        limit: usize::MAX,
        cap,
    };
    let theta0 = join(q0, w0);
    let bound = settings.gain_bound.unwrap_or(10.0 * theta0.norm().max(1.0));
    if !(bound.is_finite() && bound > 0.0) {
        return Err(CoreError::invalid(
            "gain_bound",
            "must be a positive number",
        ));
    }
    let mut start = theta0.clone();
    project(&mut start, bound);
    let start_rate = obj.rate(&start)?;
    let mut best = (start.clone(), start_rate, 0usize, f64::NAN);
    let mut rng = Rng(settings.seed | 1);
    // The LMI start gets most of the budget; the perturbed restarts share the rest.
    let first_share = if settings.restarts == 0 {
        settings.max_evaluations
    } else {
        settings.max_evaluations * 3 / 5
    };
    let rest_share = (settings.max_evaluations - first_share) / settings.restarts.max(1);
    let mut iterations = 0;
    for k in 0..=settings.restarts {
        cancel.check()?;
        progress(Progress::new(
            k as f64 / (settings.restarts + 1) as f64,
            format!(
                "optimizing the exact rate: start {} of {}",
                k + 1,
                settings.restarts + 1
            ),
        ));
        let x0 = if k == 0 {
            start.clone()
        } else {
            let scale = 0.05 * start.norm() / (start.len() as f64).sqrt();
            DVector::from_fn(start.len(), |i, _| {
                start[i] * (1.0 + 0.3 * rng.normal()) + scale * rng.normal()
            })
        };
        let budget = obj.evaluations + if k == 0 { first_share } else { rest_share };
        let (x, r, its, stat) = local_search(&mut obj, x0, bound, budget, cancel)?;
        iterations += its;
        if r > best.1 {
            best = (x, r, its, stat);
        }
        if best.1 >= cap {
            break;
        }
    }
    // Never worse than the start.
    if best.1 < start_rate {
        best = (start.clone(), start_rate, 0, f64::NAN);
    }
    let (q, w) = split(&best.0, n, p);
    let deadbeat = best.1 >= cap;
    Ok(OptimizeOutcome {
        q,
        w,
        rate: (!deadbeat).then_some(best.1),
        deadbeat,
        start_rate,
        evaluations: obj.evaluations,
        iterations,
        stationarity: if best.3.is_finite() { best.3 } else { 0.0 },
        gain_bound: bound,
        method: if matches!(settings.process, SamplingProcess::Poisson { .. }) {
            "BFGS with exact eigenvector gradients, gradient sampling where it stalls".into()
        } else {
            "BFGS with finite-difference gradients, gradient sampling where it stalls".into()
        },
    })
}
