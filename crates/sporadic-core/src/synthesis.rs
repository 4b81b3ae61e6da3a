//! Synthesis of the hybrid observer (docs/math.md §6) on top of LMI (23) in `lmi.rs`: one
//! design at (λ, γ), the largest γ for a λ, the smallest λ for a γ, and the λ(γ) curve. Every
//! design returned is checked twice: the LMI by eigenvalues of the returned point (a bisection
//! step counts only when that check passes) and the design by its exact mean-square rate (§7).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::cancel::CancelToken;
use crate::design::Design;
use crate::error::Result;
use crate::lmi::{Certificate, LmiAttempt, NORMALIZATION, ObserverLmi};
use crate::moments::{ExactRates, exact_rates};
use crate::progress::Progress;
use crate::rates::{DecayRate, SamplingRate};
use crate::scenario::{Rows, rows_of};
use crate::sdp::{SolverReport, SolverStatus};

/// Relative tolerance of the bisections on γ and λ.
pub const BISECTION_TOLERANCE: f64 = 1e-3;

/// A design at one (λ, γ): the CLI's `synth` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SynthesisReport {
    /// The LMI's returned point certifies it (eigenvalue check, not the solver's status).
    pub feasible: bool,
    /// λ
    pub sampling_rate: f64,
    /// γ asked of the LMI.
    pub decay_rate: f64,
    /// ε
    pub margin: f64,
    pub normalization: String,
    #[serde(rename = "Q")]
    pub q: Option<Rows>,
    #[serde(rename = "W")]
    pub w: Option<Rows>,
    #[serde(rename = "P1")]
    pub p1: Option<Rows>,
    #[serde(rename = "P2")]
    pub p2: Option<Rows>,
    pub certificate: Option<Certificate>,
    /// Exact mean-square rate of χ̃ for this (Q, W), docs/math.md §7 (≥ γ when feasible).
    pub ms_decay_rate: Option<f64>,
    pub mean_decay_rate: Option<f64>,
    pub full_loop_ms_decay_rate: Option<f64>,
    pub full_loop_mean_decay_rate: Option<f64>,
    pub mean_square_stable: Option<bool>,
    /// The exact rate confirms the certificate: ms_decay_rate ≥ γ.
    pub verified: bool,
    pub solver: SolverReport,
}

/// (Q, W) as matrices.
pub type Observer = (DMatrix<f64>, DMatrix<f64>);

/// The report of an attempt, and its (Q, W) when it is certified.
fn report(
    design: &Design,
    attempt: LmiAttempt,
    rate: SamplingRate,
    decay: DecayRate,
    margin: f64,
) -> Result<(SynthesisReport, Option<Observer>)> {
    let exact: Option<ExactRates> = match (&attempt.observer, attempt.certified) {
        (Some((q, w)), true) => Some(exact_rates(design, q, w, rate)?),
        _ => None,
    };
    let feasible = attempt.certified;
    let keep = |m: &DMatrix<f64>| feasible.then(|| rows_of(m));
    let verified = exact.is_some_and(|e| e.ms_decay_rate >= decay.get() * (1.0 - 1e-6) - 1e-9);
    let report = SynthesisReport {
        feasible,
        sampling_rate: rate.get(),
        decay_rate: decay.get(),
        margin,
        normalization: NORMALIZATION.to_string(),
        q: attempt.observer.as_ref().and_then(|(q, _)| keep(q)),
        w: attempt.observer.as_ref().and_then(|(_, w)| keep(w)),
        p1: attempt.unknowns.as_ref().and_then(|u| keep(&u.p1)),
        p2: attempt.unknowns.as_ref().and_then(|u| keep(&u.p2)),
        certificate: attempt.certificate,
        ms_decay_rate: exact.map(|e| e.ms_decay_rate),
        mean_decay_rate: exact.map(|e| e.mean_decay_rate),
        full_loop_ms_decay_rate: exact.map(|e| e.full_loop_ms_decay_rate),
        full_loop_mean_decay_rate: exact.map(|e| e.full_loop_mean_decay_rate),
        mean_square_stable: exact.map(|e| e.mean_square_stable),
        verified,
        solver: attempt.solver,
    };
    let observer = if feasible { attempt.observer } else { None };
    Ok((report, observer))
}

/// Q, W at (λ, γ) with margin ε.
pub fn synthesize(
    design: &Design,
    rate: SamplingRate,
    decay: DecayRate,
    margin: f64,
) -> Result<SynthesisReport> {
    Ok(synthesize_observer(design, rate, decay, margin)?.0)
}

/// [`synthesize`], with the certified (Q, W) as matrices for the caller to use.
pub fn synthesize_observer(
    design: &Design,
    rate: SamplingRate,
    decay: DecayRate,
    margin: f64,
) -> Result<(SynthesisReport, Option<Observer>)> {
    design.require_hurwitz()?;
    let lmi = ObserverLmi::new(design);
    let attempt = lmi.solve(rate, decay, margin)?;
    report(design, attempt, rate, decay, margin)
}

/// One step of a bisection, for the record.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BisectionStep {
    pub sampling_rate: f64,
    pub decay_rate: f64,
    pub certified: bool,
    pub solver_status: SolverStatus,
}

fn step_of(rate: SamplingRate, decay: DecayRate, a: &LmiAttempt) -> BisectionStep {
    BisectionStep {
        sampling_rate: rate.get(),
        decay_rate: decay.get(),
        certified: a.certified,
        solver_status: a.solver.status,
    }
}

/// The CLI's `max-decay` answer: the design at γ_max(λ).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MaxDecayReport {
    #[serde(flatten)]
    pub design: SynthesisReport,
    /// Largest certified γ (None when no γ > 0 certifies).
    pub decay_rate_max: Option<f64>,
    /// γ < λ − 2 max Re eig 𝔄 for every observer: the bisection's upper end.
    pub necessary_decay_rate: f64,
    pub steps: Vec<BisectionStep>,
}

/// γ_max(λ) by bisection on γ ∈ (0, λ − 2 max Re eig 𝔄): feasibility is monotone in γ, and a
/// step is accepted only when the returned point certifies the LMI.
pub fn max_decay(
    design: &Design,
    rate: SamplingRate,
    margin: f64,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<MaxDecayReport> {
    design.require_hurwitz()?;
    let lmi = ObserverLmi::new(design);
    let upper = design.best_possible_ms_decay_rate(rate);
    let mut steps = Vec::new();
    let tol = BISECTION_TOLERANCE;
    let mut best: Option<(f64, LmiAttempt)> = None;
    let mut last: Option<(f64, LmiAttempt)> = None;
    if upper > 0.0 {
        let (mut lo, mut hi) = (0.0, upper);
        // Smallest γ worth trying: if even this fails, no γ > 0 certifies (up to tol).
        let floor = upper * tol;
        let total = ((1.0 / tol).log2().ceil() as usize).max(1) + 1;
        let mut gamma = floor;
        for k in 0..=60 {
            cancel.check()?;
            progress(Progress::new(
                (k as f64 / total as f64).min(0.99),
                format!("γ = {gamma:.5}"),
            ));
            let attempt = lmi.solve(rate, DecayRate(gamma), margin)?;
            steps.push(step_of(rate, DecayRate(gamma), &attempt));
            if attempt.certified {
                lo = gamma;
                best = Some((gamma, attempt));
            } else {
                hi = gamma;
                last = Some((gamma, attempt));
                if best.is_none() && gamma <= floor {
                    break;
                }
            }
            if hi - lo <= tol * hi {
                break;
            }
            gamma = 0.5 * (lo + hi);
        }
    }
    progress(Progress::new(1.0, "done"));
    let decay_rate_max = best.as_ref().map(|(g, _)| *g);
    let (gamma, attempt) = match (best, last) {
        (Some(b), _) => b,
        (None, Some(l)) => l,
        (None, None) => {
            // λ ≤ 2 max Re eig 𝔄: no γ > 0 is possible; solve once at a tiny γ for the record.
            let g = 1e-6;
            (g, lmi.solve(rate, DecayRate(g), margin)?)
        }
    };
    Ok(MaxDecayReport {
        design: report(design, attempt, rate, DecayRate(gamma), margin)?.0,
        decay_rate_max,
        necessary_decay_rate: upper,
        steps,
    })
}

/// The CLI's `min-rate` answer: the design at λ_min(γ).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MinRateReport {
    #[serde(flatten)]
    pub design: SynthesisReport,
    /// Smallest certified λ (None when none up to the search cap certifies).
    pub sampling_rate_min: Option<f64>,
    /// γ + 2 max Re eig 𝔄: no observer of this structure does with less (docs/math.md §7).
    pub necessary_sampling_rate: f64,
    pub method: MinRateMethod,
    pub steps: Vec<BisectionStep>,
}

/// How λ_min was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MinRateMethod {
    /// p = 1: the single SDP of docs/math.md §7's hint, then a certified search around it.
    #[serde(rename = "single SDP (p = 1) with certified back-off")]
    SingleSdp,
    /// A bisection on λ with certified steps.
    #[serde(rename = "bisection")]
    Bisection,
}

impl std::fmt::Display for MinRateMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MinRateMethod::SingleSdp => "single SDP (p = 1) with certified back-off",
            MinRateMethod::Bisection => "bisection",
        })
    }
}

/// Largest λ tried before declaring γ out of reach.
const MAX_SAMPLING_RATE: f64 = 1e6;

/// λ_min(γ) for a prepared LMI: for p = 1 one SDP gives the optimal λ*, then the smallest
/// certified λ above it is found by backing off geometrically (the optimum itself sits on the
/// boundary, where the returned points do not certify); for p > 1, or when that fails, a
/// bisection on λ ∈ (γ + 2 max Re eig 𝔄, ∞) with certified steps.
pub(crate) fn min_rate_with(
    lmi: &ObserverLmi,
    design: &Design,
    decay: DecayRate,
    margin: f64,
    cancel: &CancelToken,
) -> Result<MinRateReport> {
    let tol = BISECTION_TOLERANCE;
    let necessary = lmi.necessary_sampling_rate(decay);
    let mut steps = Vec::new();
    let attempt_at = |rate: f64, steps: &mut Vec<BisectionStep>| -> Result<LmiAttempt> {
        cancel.check()?;
        let a = lmi.solve(SamplingRate(rate), decay, margin)?;
        steps.push(step_of(SamplingRate(rate), decay, &a));
        Ok(a)
    };
    // Bracket [lo, hi]: lo known (or assumed) not to certify, hi certified.
    let mut lo = necessary;
    let mut best: Option<(f64, LmiAttempt)> = None;
    let mut method = MinRateMethod::Bisection;
    let single = if design.dims.outputs == 1 {
        lmi.min_rate_single_sdp(decay)?.0
    } else {
        None
    };
    if let Some(star) = single
        && star.is_finite()
        && star > 0.0
    {
        // The optimum sits on the boundary, where points do not certify: back off.
        let mut delta = tol;
        for _ in 0..8 {
            let rate = star * (1.0 + delta) + 1e-9;
            let attempt = attempt_at(rate, &mut steps)?;
            if attempt.certified {
                best = Some((rate, attempt));
                break;
            }
            lo = lo.max(rate);
            delta *= 4.0;
        }
        // λ* is the optimum of a relaxation (no margins, P2 = 1 only fixes the scale), so the
        // certified λ_min is not below it: λ* brackets from below.
        if best.is_some() {
            lo = lo.max(star);
            method = MinRateMethod::SingleSdp;
        }
    }
    if best.is_none() {
        let mut hi = (2.0 * lo).max(lo + 1.0);
        while hi <= MAX_SAMPLING_RATE {
            let attempt = attempt_at(hi, &mut steps)?;
            if attempt.certified {
                best = Some((hi, attempt));
                break;
            }
            lo = hi;
            hi *= 2.0;
        }
    }
    // Bisection between the last failure (or the necessary bound) and the best success.
    if let Some((mut hi, mut attempt_hi)) = best.take() {
        // Relative to hi, but not below tol·γ: with lo = 0 (a bound γ + 2 max Re eig 𝔄 ≤ 0)
        // a purely relative test would halve hi until it underflows.
        while hi - lo > tol * hi.max(decay.get()) {
            let mid = 0.5 * (lo + hi);
            let attempt = attempt_at(mid, &mut steps)?;
            if attempt.certified {
                hi = mid;
                attempt_hi = attempt;
            } else {
                lo = mid;
            }
        }
        best = Some((hi, attempt_hi));
    }
    let sampling_rate_min = best.as_ref().map(|(r, _)| *r);
    let (rate, attempt) = match best {
        Some(b) => b,
        None => {
            let r = MAX_SAMPLING_RATE;
            (r, lmi.solve(SamplingRate(r), decay, margin)?)
        }
    };
    Ok(MinRateReport {
        design: report(design, attempt, SamplingRate(rate), decay, margin)?.0,
        sampling_rate_min,
        necessary_sampling_rate: necessary,
        method,
        steps,
    })
}

/// λ_min(γ) for a design.
pub fn min_rate(
    design: &Design,
    decay: DecayRate,
    margin: f64,
    cancel: &CancelToken,
) -> Result<MinRateReport> {
    design.require_hurwitz()?;
    let lmi = ObserverLmi::new(design);
    min_rate_with(&lmi, design, decay, margin, cancel)
}

/// One point of the λ(γ) curve.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CurvePoint {
    pub decay_rate: f64,
    /// LMI minimum λ for this γ (None when out of reach).
    pub sampling_rate_min: Option<f64>,
    /// Exact mean-square rate of the design found at (λ_min, γ).
    pub ms_decay_rate: Option<f64>,
    /// γ + 2 max Re eig 𝔄: holds for every design (docs/math.md §7).
    pub necessary_sampling_rate: f64,
    pub solves: usize,
}

/// The CLI's `curve` answer.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CurveReport {
    pub points: Vec<CurvePoint>,
    pub margin: f64,
    pub normalization: String,
}

/// A uniform grid of decay rates γ, ends included.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecayGrid {
    pub from: f64,
    pub to: f64,
    pub points: usize,
}

impl DecayGrid {
    pub fn values(&self) -> Vec<f64> {
        let DecayGrid { from, to, points } = *self;
        (0..points)
            .map(|k| {
                if points == 1 {
                    from
                } else {
                    from + (to - from) * k as f64 / (points - 1) as f64
                }
            })
            .collect()
    }
}

/// The λ(γ) curve on a uniform γ grid (ends included), points computed in parallel on
/// `threads` threads from one assembled LMI.
pub fn curve(
    design: &Design,
    grid: DecayGrid,
    margin: f64,
    threads: usize,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<CurveReport> {
    design.require_hurwitz()?;
    let lmi = ObserverLmi::new(design);
    let points = grid.points;
    let grid = grid.values();
    let mut done = 0usize;
    let results = crate::parallel::map_indexed(
        points,
        threads,
        |k| {
            cancel.check()?;
            let r = min_rate_with(&lmi, design, DecayRate(grid[k]), margin, cancel)?;
            Ok(CurvePoint {
                decay_rate: grid[k],
                sampling_rate_min: r.sampling_rate_min,
                ms_decay_rate: r.design.ms_decay_rate,
                necessary_sampling_rate: r.necessary_sampling_rate,
                solves: r.steps.len() + usize::from(r.method == MinRateMethod::SingleSdp),
            })
        },
        &mut |_, r: &Result<CurvePoint>| {
            done += 1;
            if let Ok(p) = r {
                progress(Progress::new(
                    done as f64 / points as f64,
                    format!(
                        "γ = {:.4}: λ_min = {}",
                        p.decay_rate,
                        p.sampling_rate_min
                            .map_or("—".into(), |v| format!("{v:.4}"))
                    ),
                ));
            }
        },
    );
    let points = results.into_iter().collect::<Result<Vec<_>>>()?;
    Ok(CurveReport {
        points,
        margin,
        normalization: NORMALIZATION.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn example1() -> Design {
        let (_, m) = Scenario::from_json(include_str!("../../../assets/presets/example1.json"))
            .expect("preset");
        crate::design::design(&m).expect("design")
    }

    #[test]
    fn decay_grid_is_uniform_with_both_ends() {
        let g = DecayGrid {
            from: 0.02,
            to: 0.12,
            points: 6,
        };
        let v = g.values();
        assert_eq!(v.first(), Some(&0.02));
        assert!((v[5] - 0.12).abs() < 1e-15 && v.len() == 6);
        assert!(v.windows(2).all(|w| ((w[1] - w[0]) - 0.02).abs() < 1e-12));
        let one = DecayGrid {
            from: 0.3,
            to: 0.3,
            points: 1,
        };
        assert_eq!(one.values(), vec![0.3]);
    }

    #[test]
    fn a_feasible_design_is_verified_by_its_exact_rate_and_an_infeasible_one_has_no_observer() {
        let d = example1();
        let (ok, observer) =
            synthesize_observer(&d, SamplingRate(2.0), DecayRate(0.1), 1e-3).expect("runs");
        assert!(ok.feasible && ok.verified && observer.is_some());
        assert!(ok.ms_decay_rate.expect("exact") >= 0.1);
        // Beyond λ − 2 max Re eig 𝔄 no design exists: not certified, nothing reported.
        let too_fast = d.best_possible_ms_decay_rate(SamplingRate(2.0)) + 0.5;
        let (bad, none) =
            synthesize_observer(&d, SamplingRate(2.0), DecayRate(too_fast), 1e-3).expect("runs");
        assert!(!bad.feasible && !bad.verified && none.is_none());
        assert!(bad.q.is_none() && bad.ms_decay_rate.is_none());
    }

    #[test]
    fn max_decay_accepts_only_certified_steps_below_the_necessary_bound() {
        let d = example1();
        let r = max_decay(
            &d,
            SamplingRate(2.0),
            1e-3,
            &CancelToken::new(),
            &mut |_| {},
        )
        .expect("runs");
        let g = r.decay_rate_max.expect("feasible at λ = 2");
        assert!(g < r.necessary_decay_rate);
        for s in &r.steps {
            assert!(!s.certified || s.decay_rate <= g, "{s:?}");
        }
        assert!(r.design.feasible && r.design.decay_rate == g);
    }
}
