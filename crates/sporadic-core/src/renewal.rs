//! Exact mean-square analysis for every sampling process the simulator has (docs/math.md
//! §7b): renewal processes with i.i.d. intervals τ of mean 1/λ.
//!
//! ```text
//! Σ⁺ = 𝒯(Σ) = E[N e^{Mτ} Σ e^{Mᵀτ} Nᵀ]                          at the samples     (7b.2)
//! K_r = (N ⊗ N) E[e^{(M⊕M + rI)τ}],   r⋆ = sup{r ∈ 𝒟 : ρ(K_r) < 1}  the E‖χ̃‖² rate  (7b.4)
//! ```
//!
//! with the closed forms of E[e^{Cτ}] of 7b.7 (Poisson λ(λI − C)⁻¹, periodic e^{C/λ},
//! Erlang-k (I − C/(kλ))^{−k}, uniform by Van Loan's block exponential). Everything acts on
//! symmetric matrices through the half-vectorization of `moments.rs` (the operators are
//! positive, so their spectral radius is a real eigenvalue there). Poisson and Erlang also
//! have finite generators (7b.6, 7b.7): −sa(𝓛) and −sa(𝓛_k) give r⋆ without a root search,
//! and a test checks that both routes agree. Pareto intervals admit no exponential rate for
//! any design (7b.8): a verdict instead.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::assumptions::exosystem_modes;
use crate::design::Design;
use crate::error::{CoreError, Result};
use crate::linalg::{eigenvalues, expm, spectral_abscissa, triangle_len};
use crate::moments::{error_flow, exact_rates, jump_reset, second_moment_generator};
use crate::rates::SamplingRate;
use crate::scenario::SamplingProcess;

/// Below this spectral radius of N e^{M/λ}, a periodic design is reported as (numerically)
/// deadbeat rather than with a rate (−2λ ln ρ > 41 λ).
pub const DEADBEAT_RADIUS: f64 = 1e-9;

/// Largest generator the Erlang block form builds (k · d(d+1)/2); beyond it the closed form
/// and a root search give the same rate.
const MAX_ERLANG_GENERATOR: usize = 1500;

/// The exact behaviour of a design's estimation error χ̃ under a sampling process.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ProcessRates {
    /// The process, as in the scenario.
    pub process: String,
    /// r⋆: E‖χ̃(t)‖² ≤ c e^{−rt} for every r below it (absent: no exponential rate, see
    /// `verdict`; or deadbeat).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ms_decay_rate: Option<f64>,
    /// The rate of ‖E χ̃(t)‖, where it is exactly computable (Poisson, periodic, Erlang).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_decay_rate: Option<f64>,
    /// χ̃ decays in mean square (and with 𝔄_c Hurwitz the whole loop does).
    pub mean_square_stable: bool,
    /// A periodic design whose sample-to-sample map is (numerically) nilpotent.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub deadbeat: bool,
    /// One sentence for people.
    pub verdict: String,
}

/// X ↦ F X + X Fᵀ on the half-vectorization.
pub(crate) fn sym_flow(flow: &DMatrix<f64>) -> DMatrix<f64> {
    let d = flow.nrows();
    second_moment_generator(flow, &DMatrix::identity(d, d), SamplingRate(0.0))
}

/// X ↦ J X Jᵀ on the half-vectorization.
pub(crate) fn sym_congruence(jump: &DMatrix<f64>) -> DMatrix<f64> {
    let d = jump.nrows();
    let dim = triangle_len(d);
    second_moment_generator(&DMatrix::zeros(d, d), jump, SamplingRate(1.0))
        + DMatrix::identity(dim, dim)
}

/// The spectral radius (largest eigenvalue modulus).
pub(crate) fn spectral_radius(a: &DMatrix<f64>) -> Result<f64> {
    Ok(eigenvalues(a)?
        .into_iter()
        .map(|(re, im)| re.hypot(im))
        .fold(0.0, f64::max))
}

fn inverse(a: &DMatrix<f64>, what: &str) -> Result<DMatrix<f64>> {
    a.clone()
        .try_inverse()
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .ok_or_else(|| CoreError::Numerical(format!("{what}: singular matrix")))
}

/// E[e^{Cτ}] for the interval law of `process` (docs/math.md 7b.7), or None where the
/// expectation diverges. Pareto has no closed form here (its verdict needs none).
pub fn interval_expectation(
    process: &SamplingProcess,
    c: &DMatrix<f64>,
) -> Result<Option<DMatrix<f64>>> {
    let d = c.nrows();
    let eye = DMatrix::<f64>::identity(d, d);
    Ok(Some(match *process {
        SamplingProcess::Poisson { rate } => {
            if spectral_abscissa(c)? >= rate {
                return Ok(None);
            }
            inverse(&(&eye * rate - c), "E[e^{Cτ}] (Poisson)")? * rate
        }
        SamplingProcess::Periodic { rate } => expm(&(c / rate))?,
        SamplingProcess::Erlang { rate, shape } => {
            let kl = f64::from(shape) * rate;
            if spectral_abscissa(c)? >= kl {
                return Ok(None);
            }
            let step = inverse(&(&eye - c / kl), "E[e^{Cτ}] (Erlang)")?;
            matrix_power(&step, shape)
        }
        SamplingProcess::Uniform { rate } => {
            // Van Loan: exp([[C, I], [0, 0]] T) has ∫₀ᵀ e^{Cs} ds in its top-right block.
            let horizon = 2.0 / rate;
            let mut big = DMatrix::zeros(2 * d, 2 * d);
            big.view_mut((0, 0), (d, d)).copy_from(c);
            big.view_mut((0, d), (d, d)).copy_from(&eye);
            let e = expm(&(big * horizon))?;
            e.view((0, d), (d, d)).into_owned() * (rate / 2.0)
        }
        SamplingProcess::Pareto { .. } => return Ok(None),
    }))
}

fn matrix_power(a: &DMatrix<f64>, k: u32) -> DMatrix<f64> {
    let d = a.nrows();
    let mut result = DMatrix::<f64>::identity(d, d);
    let mut base = a.clone();
    let mut k = k;
    while k > 0 {
        if k & 1 == 1 {
            result = &result * &base;
        }
        base = &base * &base;
        k >>= 1;
    }
    result
}

/// ρ(K_r) for the error flow `m` and reset `n` on the half-vectorization (None where K_r
/// diverges, or is too large to represent: either way ρ ≥ 1 for the root search).
pub fn tilted_radius(
    process: &SamplingProcess,
    sym_m: &DMatrix<f64>,
    sym_n: &DMatrix<f64>,
    r: f64,
) -> Result<Option<f64>> {
    Ok(tilted_radius_or_bound(process, sym_m, sym_n, r)?.map(|(rho, _)| rho))
}

/// [`tilted_radius`], and whether the number is ρ itself (true) or only an upper bound of a
/// ρ far below 1 (false: then its logarithm is no use for interpolation).
fn tilted_radius_or_bound(
    process: &SamplingProcess,
    sym_m: &DMatrix<f64>,
    sym_n: &DMatrix<f64>,
    r: f64,
) -> Result<Option<(f64, bool)>> {
    let dim = sym_m.nrows();
    let c = sym_m + DMatrix::<f64>::identity(dim, dim) * r;
    let expectation = match interval_expectation(process, &c) {
        Ok(Some(e)) if e.iter().all(|v| v.is_finite()) => e,
        Ok(_) => return Ok(None),
        // An overflowing exponential is a divergent expectation here.
        Err(CoreError::Numerical(_)) => return Ok(None),
        Err(e) => return Err(e),
    };
    let k = sym_n * expectation;
    // Entries this large mean ρ far above 1 (and would defeat the eigenvalue iteration).
    if k.amax() > 1e150 {
        return Ok(None);
    }
    // Entries this small bound ρ ≤ ‖K‖_∞ far below 1 (and underflow the iteration).
    if k.amax() < 1e-100 {
        return Ok(Some((k.amax() * k.nrows() as f64, false)));
    }
    Ok(Some((spectral_radius(&k)?, true)))
}

/// The right end r_𝒟 of the domain where K_r is finite (exclusive), given sa(M).
fn domain_end(process: &SamplingProcess, sa_m: f64) -> f64 {
    match *process {
        SamplingProcess::Poisson { rate } => rate - 2.0 * sa_m,
        SamplingProcess::Erlang { rate, shape } => f64::from(shape) * rate - 2.0 * sa_m,
        SamplingProcess::Periodic { .. } | SamplingProcess::Uniform { .. } => f64::INFINITY,
        SamplingProcess::Pareto { .. } => -2.0 * sa_m,
    }
}

/// r⋆ by a root search of ρ(K_r) = 1 (7b.4), for any law with a closed form: the route that
/// needs no generator. Returns (r⋆, tail-limited): when ρ stays below 1 up to r_𝒟 the rate
/// is r_𝒟 itself. None for Pareto, or when no bracket is found.
pub fn renewal_ms_rate_by_root(
    process: &SamplingProcess,
    m: &DMatrix<f64>,
    n: &DMatrix<f64>,
) -> Result<Option<(f64, bool)>> {
    if matches!(process, SamplingProcess::Pareto { .. }) {
        return Ok(None);
    }
    let (sym_m, sym_n) = (sym_flow(m), sym_congruence(n));
    let sa_m = spectral_abscissa(m)?;
    let end = domain_end(process, sa_m);
    let rate = process.rate();
    let scale = 1.0 + crate::linalg::norm1(m) + rate;
    // A lower end with ρ < 1 (K_r → 0 as r → −∞).
    let mut lo = -2.0 * scale;
    let mut found = false;
    for _ in 0..60 {
        if tilted_radius(process, &sym_m, &sym_n, lo)?.is_some_and(|rho| rho < 1.0) {
            found = true;
            break;
        }
        lo *= 2.0;
    }
    if !found {
        return Ok(None);
    }
    // An upper end with ρ ≥ 1, or the domain's end.
    let margin = 1e-9 * scale;
    let mut hi;
    if end.is_finite() {
        hi = end - margin;
        if tilted_radius(process, &sym_m, &sym_n, hi)?.is_some_and(|rho| rho < 1.0) {
            return Ok(Some((end, true)));
        }
    } else {
        hi = rate.max(1.0);
        let mut bracketed = false;
        for _ in 0..60 {
            match tilted_radius(process, &sym_m, &sym_n, hi)? {
                Some(rho) if rho >= 1.0 => {
                    bracketed = true;
                    break;
                }
                Some(0.0) => return Ok(Some((f64::INFINITY, false))),
                _ => {
                    lo = hi;
                    hi *= 2.0;
                }
            }
        }
        if !bracketed {
            return Ok(None);
        }
    }
    // ln ρ(K_r) is convex and increasing (7b.4 (c)): regula falsi with the Illinois
    // modification on it converges in about a dozen evaluations; bisection guards the
    // ends of the domain, where ρ is not finite, and wherever only a bound of ρ is known.
    // `log_rho` is (ρ < 1, ln ρ when ρ itself is known).
    let log_rho = |r: f64| -> Result<(bool, Option<f64>)> {
        Ok(match tilted_radius_or_bound(process, &sym_m, &sym_n, r)? {
            Some((rho, exact)) => (
                rho < 1.0,
                (exact && rho > 0.0 && rho.is_finite()).then(|| rho.ln()),
            ),
            None => (false, None),
        })
    };
    let mut f_lo = log_rho(lo)?.1;
    let mut f_hi = log_rho(hi)?.1;
    let mut side = 0i8;
    for _ in 0..200 {
        if (hi - lo) <= 1e-13 * (1.0 + lo.abs().max(hi.abs())) {
            break;
        }
        let mid = match (f_lo, f_hi) {
            (Some(fl), Some(fh)) if fh > 0.0 && fl < 0.0 => {
                let x = (lo * fh - hi * fl) / (fh - fl);
                if x > lo && x < hi { x } else { 0.5 * (lo + hi) }
            }
            _ => 0.5 * (lo + hi),
        };
        match log_rho(mid)? {
            (_, Some(0.0)) => return Ok(Some((mid, false))),
            (true, f) => {
                lo = mid;
                f_lo = f;
                if side == -1 {
                    f_hi = f_hi.map(|x| x / 2.0);
                }
                side = -1;
            }
            (false, f) => {
                hi = mid;
                f_hi = f;
                if side == 1 {
                    f_lo = f_lo.map(|x| x / 2.0);
                }
                side = 1;
            }
        }
    }
    Ok(Some((0.5 * (lo + hi), false)))
}

/// The Erlang-k generators of 7b.7: the second moment on k copies of Sym (𝓛_k) and the mean
/// on k copies of R^d, both with stages 1 … k; the end of stage k is a sample.
fn erlang_generator(flow: &DMatrix<f64>, jump: &DMatrix<f64>, rate: f64, k: usize) -> DMatrix<f64> {
    let dim = flow.nrows();
    let kl = k as f64 * rate;
    let mut g = DMatrix::zeros(k * dim, k * dim);
    let eye = DMatrix::<f64>::identity(dim, dim);
    for j in 0..k {
        g.view_mut((j * dim, j * dim), (dim, dim))
            .copy_from(&(flow - &eye * kl));
        if j == 0 {
            g.view_mut((0, (k - 1) * dim), (dim, dim))
                .copy_from(&(jump * kl));
        } else {
            g.view_mut((j * dim, (j - 1) * dim), (dim, dim))
                .copy_from(&(&eye * kl));
        }
    }
    g
}

/// r⋆ = −sa(𝓛_k) and the mean rate −sa of the mean's block generator, for Erlang-k
/// intervals of mean 1/λ (None when the block form would exceed its size limit).
pub fn erlang_rates(
    m: &DMatrix<f64>,
    n: &DMatrix<f64>,
    rate: f64,
    k: u32,
) -> Result<Option<(f64, f64)>> {
    let k = k as usize;
    let dim = triangle_len(m.nrows());
    if k * dim > MAX_ERLANG_GENERATOR {
        return Ok(None);
    }
    let ms = erlang_generator(&sym_flow(m), &sym_congruence(n), rate, k);
    let mean = erlang_generator(m, n, rate, k);
    Ok(Some((-spectral_abscissa(&ms)?, -spectral_abscissa(&mean)?)))
}

/// The Pareto verdict of docs/math.md 7b.8, from sa(M) and the largest Jordan block of M on
/// the imaginary axis.
fn pareto_verdict(m: &DMatrix<f64>, alpha: f64) -> Result<(bool, String)> {
    let sa = spectral_abscissa(m)?;
    let tol = 1e-9 * (1.0 + crate::linalg::norm1(m));
    if sa > tol {
        return Ok((
            false,
            format!(
                "diverges: under Pareto intervals (α = {alpha}) no design decays in mean square, \
                 and this one grows exponentially — max Re eig M = {sa:.4} > 0, so a long gap \
                 (P(τ > t) ~ t^(−α)) lets χ̃ grow like e^(2·{sa:.4}·t) (docs/math.md 7b.8)"
            ),
        ));
    }
    let k = exosystem_modes(m)?
        .modes
        .iter()
        .filter(|(re, _, _)| re.abs() <= tol.sqrt())
        .map(|(_, _, j)| *j)
        .max()
        .unwrap_or(1);
    let eta = 2.0 * (k as f64 - 1.0) - alpha;
    Ok(if eta > 0.0 {
        (
            false,
            format!(
                "diverges polynomially, at least like t^{eta:.3}: the largest Jordan block of M \
                 on the imaginary axis has size {k} and 2(k − 1) > α = {alpha} (7b.8)"
            ),
        )
    } else if eta == 0.0 {
        (
            false,
            format!("does not converge: 2(k − 1) = α with k = {k} (7b.8, borderline)"),
        )
    } else {
        (
            false,
            format!(
                "no exponential rate for any design (the internal model's modes are on the \
                 imaginary axis, 7b.8); 2(k − 1) < α (k = {k}): whether E‖χ̃‖² converges \
                 polynomially depends on ρ(K₀), which is not computed for Pareto intervals"
            ),
        )
    })
}

/// The exact rates of the design with observer (Q, W) under `process` (its mean rate is
/// the process's λ).
pub fn process_rates(
    design: &Design,
    q: &DMatrix<f64>,
    w: &DMatrix<f64>,
    process: &SamplingProcess,
) -> Result<ProcessRates> {
    let m = error_flow(design, q, w);
    let n = jump_reset(design.n, design.dims.outputs);
    let name = process.name();
    let beta = design.extended_closed_loop_decay;
    let stable = |r: f64| r > 0.0 && beta > 0.0;
    let rated = |ms: f64, mean: Option<f64>, how: &str| ProcessRates {
        process: name.clone(),
        ms_decay_rate: Some(ms),
        mean_decay_rate: mean,
        mean_square_stable: stable(ms),
        deadbeat: false,
        verdict: if stable(ms) {
            format!(
                "mean-square stable under {name} sampling: E‖χ̃‖² decays at rate {ms:.4} ({how})"
            )
        } else {
            format!("not mean-square stable under {name} sampling: exact rate {ms:.4} ({how})")
        },
    };
    Ok(match *process {
        SamplingProcess::Poisson { rate } => {
            let r = exact_rates(design, q, w, SamplingRate(rate))?;
            rated(r.ms_decay_rate, Some(r.mean_decay_rate), "−sa(𝓛), §7")
        }
        SamplingProcess::Periodic { rate } => {
            let phi = &n * expm(&(&m / rate))?;
            let rho = spectral_radius(&phi)?;
            if rho <= DEADBEAT_RADIUS {
                ProcessRates {
                    process: name.clone(),
                    ms_decay_rate: None,
                    mean_decay_rate: None,
                    mean_square_stable: beta > 0.0,
                    deadbeat: true,
                    verdict: format!(
                        "deadbeat under periodic sampling: ρ(N e^(M/λ)) = {rho:.3e}, so χ̃ \
                         vanishes after a few samples (finite-time convergence, 7b.9)"
                    ),
                }
            } else {
                let ms = -2.0 * rate * rho.ln();
                rated(ms, Some(ms / 2.0), "−2λ ln ρ(N e^(M/λ)), 7b.7")
            }
        }
        SamplingProcess::Erlang { rate, shape } => match erlang_rates(&m, &n, rate, shape)? {
            Some((ms, mean)) => rated(ms, Some(mean), "−sa(𝓛_k), 7b.7"),
            None => match renewal_ms_rate_by_root(process, &m, &n)? {
                Some((ms, _)) => rated(ms, None, "root of ρ(K_r) = 1, 7b.4"),
                None => unknown(&name),
            },
        },
        SamplingProcess::Uniform { .. } => match renewal_ms_rate_by_root(process, &m, &n)? {
            Some((ms, _)) if ms.is_finite() => rated(ms, None, "root of ρ(K_r) = 1, 7b.4"),
            _ => unknown(&name),
        },
        SamplingProcess::Pareto { shape, .. } => {
            let (stable, verdict) = pareto_verdict(&m, shape)?;
            ProcessRates {
                process: name.clone(),
                ms_decay_rate: None,
                mean_decay_rate: None,
                mean_square_stable: stable,
                deadbeat: false,
                verdict,
            }
        }
    })
}

fn unknown(name: &str) -> ProcessRates {
    ProcessRates {
        process: name.to_string(),
        ms_decay_rate: None,
        mean_decay_rate: None,
        mean_square_stable: false,
        deadbeat: false,
        verdict: format!(
            "unknown under {name} sampling: the root search of ρ(K_r) = 1 found no bracket"
        ),
    }
}

/// The fourth moment of χ̃ grows for generic initial states (docs/math.md 7b.10): then the
/// Monte-Carlo estimate of E‖χ̃‖² has a relative error that grows exponentially in time.
pub fn fourth_moment_grows(m: &DMatrix<f64>, process: &SamplingProcess) -> Result<bool> {
    let sa = spectral_abscissa(m)?;
    Ok(match *process {
        SamplingProcess::Poisson { rate } => rate <= 4.0 * sa,
        SamplingProcess::Erlang { rate, shape } => f64::from(shape) * rate <= 4.0 * sa,
        SamplingProcess::Pareto { .. } => sa > 0.0,
        SamplingProcess::Periodic { .. } | SamplingProcess::Uniform { .. } => false,
    })
}
