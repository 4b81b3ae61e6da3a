//! Synthesis of the hybrid observer (docs/math.md §6) on top of LMI (23) in `lmi.rs`: one
//! design at (λ, γ), the largest γ for a λ, the smallest λ for a γ, and the λ(γ) curve. Every
//! design returned is checked twice: the LMI by eigenvalues of the returned point (a bisection
//! step counts only when that check passes) and the design by its exact mean-square rate (§7).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::cancel::CancelToken;
use crate::design::Design;
use crate::error::{CoreError, Result};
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
    /// −max Re eig 𝔄_c: when ≤ 0 (a given stabilizer that does not stabilize), χ̃ may decay
    /// but the full loop does not (full_loop_ms_decay_rate < 0).
    pub extended_closed_loop_decay: f64,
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
        extended_closed_loop_decay: design.extended_closed_loop_decay,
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
    let lmi = ObserverLmi::new(design);
    let attempt = synthesis_attempt(&lmi, rate, decay, margin, &CancelToken::new())?.attempt;
    report(design, attempt, rate, decay, margin)
}

/// What `synth` did at (λ, γ): its attempt and the work it took.
struct SynthesisAttempt {
    attempt: LmiAttempt,
    solves: usize,
    iterations: u64,
}

/// What `synth` does at (λ, γ): for n + p ≤ [`crate::lmi::IPM_MAX_DIMENSION`] a probe by
/// the dense interior-point method, which ends it when it proves infeasibility; then one
/// clarabel solve in the design's coordinates, whose point is the design when it certifies
/// (else the probe's, when that certified); when neither certifies nor proves infeasibility,
/// [`approach_from_above`]. The searches
/// end with this very computation 1 % below their answer, so `synth` there never certifies
/// what the search did not. `cancel` only stops it (a search's cancel reaches its last check).
fn synthesis_attempt(
    lmi: &ObserverLmi,
    rate: SamplingRate,
    decay: DecayRate,
    margin: f64,
    cancel: &CancelToken,
) -> Result<SynthesisAttempt> {
    let infeasible = |a: &LmiAttempt| a.solver.status == crate::sdp::SolverStatus::PrimalInfeasible;
    // A probe first where it is the dense interior-point method: its negative optimum proves
    // there is nothing to certify (the searches' last check, 1 % below their answer, is such
    // a λ), and clarabel's point, better conditioned, is the design shown otherwise.
    let probe = if lmi.dimension() <= crate::lmi::IPM_MAX_DIMENSION {
        let probe = lmi.probe(rate, decay, margin)?;
        if infeasible(&probe) {
            let iterations = u64::from(probe.solver.iterations.max(1));
            return Ok(SynthesisAttempt {
                attempt: probe,
                solves: 1,
                iterations,
            });
        }
        Some(probe)
    } else {
        None
    };
    let probed = u64::from(probe.as_ref().map_or(0, |p| p.solver.iterations.max(1)));
    let probes = usize::from(probe.is_some());
    let first = lmi.solve(rate, decay, margin)?;
    let iterations = probed + u64::from(first.solver.iterations.max(1));
    if first.certified || infeasible(&first) {
        return Ok(SynthesisAttempt {
            attempt: first,
            solves: probes + 1,
            iterations,
        });
    }
    if let Some(probe) = probe.filter(|p| p.certified) {
        return Ok(SynthesisAttempt {
            attempt: probe,
            solves: probes + 1,
            iterations,
        });
    }
    // p > 1 above LMI (23)'s infimum: posed in the coordinates of the regularized Riccati
    // point at λ, as the p > 1 searches probe (`two-output`: their λ_min lies 2.5·10⁻⁴ above
    // the infimum, where the design's coordinates stall), so `synth` at a search's λ_min
    // certifies as the search did.
    let mut solves = probes + 1;
    let mut iterations = iterations;
    if lmi.outputs() > 1
        && let Some(inf) = infimum_of(lmi, decay)?
        && let Some(frame) = riccati_frame(lmi, &inf, rate, decay)
    {
        let framed = frame.solve(rate, decay, margin)?;
        solves += 1;
        iterations += u64::from(framed.solver.iterations.max(1));
        if framed.certified {
            return Ok(SynthesisAttempt {
                attempt: framed,
                solves,
                iterations,
            });
        }
    }
    let approach = approach_from_above(lmi, rate, decay, margin, cancel)?;
    Ok(SynthesisAttempt {
        attempt: approach.attempt.unwrap_or(first),
        solves: solves + approach.solves,
        iterations: iterations + approach.iterations,
    })
}

/// LMI (23)'s infimum at γ for the design's (𝔄, H2) ([`crate::infimum::infimum`]).
fn infimum_of(lmi: &ObserverLmi, decay: DecayRate) -> Result<Option<crate::infimum::Infimum>> {
    let (extended, h2) = lmi.matrices();
    crate::infimum::infimum(extended, h2, decay)
}

/// LMI (23) posed in the coordinates of the regularized Riccati point at λ
/// ([`crate::infimum::point_near`]), None when there is no such point (λ not above the
/// infimum's upper end, a failed Riccati equation, or P1 not positive definite).
fn riccati_frame(
    lmi: &ObserverLmi,
    inf: &crate::infimum::Infimum,
    rate: SamplingRate,
    decay: DecayRate,
) -> Option<ObserverLmi> {
    let (extended, h2) = lmi.matrices();
    let point = crate::infimum::point_near(extended, h2, decay, inf, rate)?;
    lmi.in_coordinates_near(&point)
}

/// Solves of LMI (23) that [`approach_from_above`] may spend (in work: typical solves).
const APPROACH_SOLVES: f64 = 4.0;

/// What [`approach_from_above`] found and spent.
struct Approach {
    attempt: Option<LmiAttempt>,
    solves: usize,
    iterations: u64,
}

/// A certified point at (λ, γ) when the design's coordinates gave none (a stalled or
/// reduced-accuracy solve, as near λ_min, where the certified P are badly conditioned):
/// a certified point at λ·(1 + δ), δ = 1 %, 4 %, 16 %, then λ posed in its coordinates,
/// halving the gap while λ itself does not certify — as the searches approach their
/// boundary, so `synth` at a search's λ_min certifies as the search did. At most
/// [`APPROACH_SOLVES`] solves' work; no attempt when they certify nothing at λ.
fn approach_from_above(
    lmi: &ObserverLmi,
    rate: SamplingRate,
    decay: DecayRate,
    margin: f64,
    cancel: &CancelToken,
) -> Result<Approach> {
    let mut prober = Prober::new(lmi, margin, cancel, APPROACH_SOLVES * lmi.solve_weight());
    let budget = prober.remaining;
    let mut found = None;
    let mut above = None;
    for delta in [0.01, 0.04, 0.16] {
        let r = rate.get() * (1.0 + delta);
        if prober.probe(SamplingRate(r), decay)?.verdict == Verdict::Certified {
            above = Some(r);
            break;
        }
    }
    if let Some(mut above) = above {
        while !prober.exhausted {
            let probe = prober.probe(rate, decay)?;
            if probe.verdict == Verdict::Certified {
                found = Some(probe.attempt);
                break;
            }
            let middle = 0.5 * (rate.get() + above);
            if prober.probe(SamplingRate(middle), decay)?.verdict == Verdict::Certified {
                above = middle;
            }
        }
    }
    Ok(Approach {
        attempt: found,
        solves: prober.solves(),
        iterations: budget - prober.remaining,
    })
}

/// What one probe of a search established about LMI (23) at a point (λ, γ).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The returned point passes the eigenvalue check.
    Certified,
    /// The solver answered (a point that fails the check, or a certificate of
    /// infeasibility): this solver, at this margin, does not certify the point.
    NotCertified,
    /// The solver failed (numerical error, no progress, iteration limit) on every retry:
    /// nothing is known here, and the bracket does not move.
    Unknown,
}

impl Verdict {
    fn of(a: &LmiAttempt) -> Self {
        if a.certified {
            Verdict::Certified
        } else if a.solver.claims_solution() || a.solver.claims_infeasible() {
            Verdict::NotCertified
        } else {
            Verdict::Unknown
        }
    }
}

/// One step of a search, for the record.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BisectionStep {
    pub sampling_rate: f64,
    pub decay_rate: f64,
    pub certified: bool,
    pub verdict: Verdict,
    /// The status of the last solve of this step (after retries).
    pub solver_status: SolverStatus,
    /// Solves beyond the first (the bounded formulation, other solver settings).
    pub retries: usize,
}

/// Probes LMI (23) for a search at the requested margin: each probe retries a failed solve
/// (another formulation, other solver settings) and records the step.
struct Prober<'a> {
    lmi: &'a ObserverLmi,
    margin: f64,
    cancel: &'a CancelToken,
    steps: Vec<BisectionStep>,
    /// Interior-point iterations left in the search's work budget: a solve is priced by the
    /// iterations it took, because a failing solve near the boundary runs to the iteration
    /// limit (10–25 times a typical solve's work) and a count of solves let a curve at the
    /// size limit run 97 s.
    remaining: u64,
    /// The budget ran out: every further probe is unknown without a solve.
    exhausted: bool,
    /// LMI (23) posed in the coordinates of the last certified point
    /// ([`ObserverLmi::in_coordinates_of`]): near the boundary, where the certified P are
    /// badly conditioned, the solver stalls in the design's coordinates and converges in
    /// these. Points are checked in the design's coordinates either way.
    frame: Option<ObserverLmi>,
    /// Probes of this search whose every retry failed too. From [`FRUITLESS_RETRIES`] on,
    /// a failed solve is unknown at once: in a band where the solver fails it fails with
    /// every setting (`two-output`, γ = 0.1: none of 13 such probes got a verdict from 26
    /// retries), and the retries, which run longest, were most of the search's time.
    fruitless: usize,
}

/// After this many probes whose retries all failed, a search stops retrying.
const FRUITLESS_RETRIES: usize = 2;

/// Interior-point iterations of a typical solve of LMI (23) (12–16 on the presets): the unit
/// of a search's budget is one solve of this many iterations.
const TYPICAL_ITERATIONS: u64 = 20;

/// A probe: the verdict, the attempt, and the margin it was checked with.
struct Probe {
    verdict: Verdict,
    attempt: LmiAttempt,
    margin: f64,
}

impl<'a> Prober<'a> {
    /// A prober with a work budget of `work` units (solves weighted by the LMI's size).
    fn new(lmi: &'a ObserverLmi, margin: f64, cancel: &'a CancelToken, work: f64) -> Self {
        Self {
            lmi,
            margin,
            cancel,
            steps: Vec::new(),
            remaining: ((work / lmi.solve_weight()).floor().max(1.0) as u64) * TYPICAL_ITERATIONS,
            exhausted: false,
            frame: None,
            fruitless: 0,
        }
    }

    /// The LMI as the next solve poses it.
    fn posed(&self) -> &ObserverLmi {
        self.frame.as_ref().unwrap_or(self.lmi)
    }

    /// Whether a failed solve is still worth retrying in this search, and affordable.
    fn retry(&mut self) -> bool {
        self.fruitless < FRUITLESS_RETRIES && self.take()
    }

    /// Whether a failed solve is still worth the retries with another formulation or other
    /// solver settings: only until a probe of this search has failed with every retry. In
    /// the stall band near λ_min those two retries rarely give a verdict (`two-output`'s
    /// 10-point curve, γ 0.02–0.3: one in 22 probes, on a search's first failing probe, while
    /// the retry in the design's coordinates proved infeasibility 11 times), and they run
    /// longest (docs/math.md §6, "Retries of a failed solve").
    fn retry_formulation(&mut self) -> bool {
        self.fruitless == 0 && self.retry()
    }

    /// Whether the budget allows another solve (it is charged after, by [`Self::spend`]).
    fn take(&mut self) -> bool {
        if self.remaining == 0 {
            self.exhausted = true;
            false
        } else {
            true
        }
    }

    /// Charges a solve's iterations (at least one) to the budget.
    fn spend(&mut self, report: &crate::sdp::SolverReport) {
        self.remaining = self
            .remaining
            .saturating_sub(u64::from(report.iterations.max(1)));
    }

    /// Solves so far, retries included.
    fn solves(&self) -> usize {
        self.steps.iter().map(|s| 1 + s.retries).sum()
    }

    /// The probe that ends a min-rate search 1 % below its answer: exactly what `synth` does
    /// at that λ ([`synthesis_attempt`], from the design's coordinates, whatever this search
    /// has learnt), charged to this search's budget and recorded as one step.
    fn synth_check(&mut self, rate: SamplingRate, decay: DecayRate) -> Result<Probe> {
        self.cancel.check()?;
        if !self.take() {
            return self.probe(rate, decay);
        }
        let s = synthesis_attempt(self.lmi, rate, decay, self.margin, self.cancel)?;
        self.remaining = self.remaining.saturating_sub(s.iterations);
        let probe = Probe {
            verdict: Verdict::of(&s.attempt),
            attempt: s.attempt,
            margin: self.margin,
        };
        self.record(rate, decay, &probe, s.solves - 1);
        Ok(probe)
    }

    /// Records a probe as a step, and poses the next solves in its point's coordinates when
    /// it certified.
    fn record(&mut self, rate: SamplingRate, decay: DecayRate, probe: &Probe, retries: usize) {
        if probe.verdict == Verdict::Certified
            && let Some(u) = &probe.attempt.unknowns
            && let Some(frame) = self.lmi.in_coordinates_of(u)
        {
            self.frame = Some(frame);
        }
        self.steps.push(BisectionStep {
            sampling_rate: rate.get(),
            decay_rate: decay.get(),
            certified: probe.verdict == Verdict::Certified,
            verdict: probe.verdict,
            solver_status: probe.attempt.solver.status,
            retries,
        });
    }

    /// Why the search stopped early, for its report.
    fn stopped(&self) -> Option<String> {
        self.exhausted.then(|| {
            format!(
                "the search stopped at its work limit ({} solves of LMI (23) of size {}, docs/scenario.md): its bracket is as far as it got",
                self.solves(),
                self.lmi.dimension()
            )
        })
    }

    /// A probe posed in the design's coordinates whatever this search has learnt (a λ
    /// expected below the boundary), after which the search's frame is kept, or replaced by
    /// this probe's point if it certified.
    fn probe_in_design_coordinates(
        &mut self,
        rate: SamplingRate,
        decay: DecayRate,
    ) -> Result<Probe> {
        let frame = self.frame.take();
        let probe = self.probe(rate, decay);
        if self.frame.is_none() {
            self.frame = frame;
        }
        probe
    }

    fn probe(&mut self, rate: SamplingRate, decay: DecayRate) -> Result<Probe> {
        self.cancel.check()?;
        if !self.take() {
            return Ok(Probe {
                verdict: Verdict::Unknown,
                attempt: LmiAttempt {
                    certified: false,
                    unknowns: None,
                    observer: None,
                    certificate: None,
                    solver: unsolved_report(),
                },
                margin: self.margin,
            });
        }
        let mut retries = 0;
        let mut probe = self.feasibility(self.posed(), rate, decay, &Default::default())?;
        self.spend(&probe.attempt.solver);
        // Posed in a certified point's coordinates, the SDP converges where the design's
        // stall on the feasible side, but below the boundary it may fail where the design's
        // coordinates prove infeasibility: those are tried next, and count either way.
        if probe.verdict == Verdict::Unknown && self.frame.is_some() && self.retry() {
            retries += 1;
            probe = self.feasibility(self.lmi, rate, decay, &Default::default())?;
            self.spend(&probe.attempt.solver);
        }
        // The retries of a failed solve. Near the boundary the feasibility SDP often stalls
        // (no progress): the same LMI as a bounded optimization (largest margin under a
        // trace cap) is always feasible and rarely does, but its cap can cut off designs
        // with a huge P, so it may certify and never refutes. Then other solver settings
        // (clarabel's equilibration off, more iterations), whose answer counts either way.
        if probe.verdict == Verdict::Unknown && self.retry_formulation() {
            retries += 1;
            let cap = 1e7 * (self.lmi.dimension() as f64);
            let (attempt, _) = self
                .posed()
                .solve_max_margin(rate, decay, self.margin, cap)?;
            self.spend(&attempt.solver);
            if attempt.certified {
                probe = Probe {
                    verdict: Verdict::Certified,
                    attempt,
                    margin: self.margin,
                };
            }
        }
        if probe.verdict == Verdict::Unknown && self.retry_formulation() {
            retries += 1;
            let options = crate::sdp::SolverOptions {
                dense_ipm: false,
                equilibrate: false,
                iterative_refinement: true,
                max_iter: 400,
                ..Default::default()
            };
            probe = self.feasibility(self.posed(), rate, decay, &options)?;
            self.spend(&probe.attempt.solver);
        }
        if retries > 0 && probe.verdict == Verdict::Unknown {
            self.fruitless += 1;
        }
        self.record(rate, decay, &probe, retries);
        Ok(probe)
    }

    /// One feasibility solve of `lmi` (the design's or the posed one) at the search's margin.
    fn feasibility(
        &self,
        lmi: &ObserverLmi,
        rate: SamplingRate,
        decay: DecayRate,
        options: &crate::sdp::SolverOptions,
    ) -> Result<Probe> {
        let attempt = lmi.solve_with(rate, decay, self.margin, options)?;
        Ok(Probe {
            verdict: Verdict::of(&attempt),
            attempt,
            margin: self.margin,
        })
    }
}

/// The CLI's `max-decay` answer: the design at γ_max(λ).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MaxDecayReport {
    #[serde(flatten)]
    pub design: SynthesisReport,
    /// Largest certified γ (None when no γ > 0 certifies).
    pub decay_rate_max: Option<f64>,
    /// [largest γ certified, smallest γ above it found not certified (or the necessary
    /// bound)]: where γ_max lies, as far as this solver can tell.
    pub decay_rate_bracket: Option<[f64; 2]>,
    /// γ < λ − 2 max Re eig 𝔄 for every observer: the bisection's upper end.
    pub necessary_decay_rate: f64,
    /// Present when the search stopped at its work limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    pub steps: Vec<BisectionStep>,
}

/// The next point to probe in a bracket [lo, hi] when the middle gave no verdict: the
/// fractions tried in turn, towards the certified end first.
const PROBE_FRACTIONS: [f64; 4] = [0.5, 0.75, 0.875, 0.25];

/// γ_max(λ) by bisection on γ ∈ (0, λ − 2 max Re eig 𝔄): feasibility is monotone in γ; a
/// step moves the bracket only with a verdict (certified: up; not certified: down), never
/// when the solver failed.
pub fn max_decay(
    design: &Design,
    rate: SamplingRate,
    margin: f64,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<MaxDecayReport> {
    let lmi = ObserverLmi::new(design);
    let upper = design.best_possible_ms_decay_rate(rate);
    let tol = BISECTION_TOLERANCE;
    let mut prober = Prober::new(&lmi, margin, cancel, crate::limits::MAX_SEARCH_WORK);
    let mut best: Option<(f64, Probe)> = None;
    let mut last: Option<(f64, Probe)> = None;
    let mut hi = upper;
    if upper > 0.0 {
        // First a certified γ: the smallest worth trying, then larger ones if the solver
        // fails there (a failure is no evidence that nothing certifies).
        for gamma in [upper * tol, upper * 0.01, upper * 0.1, upper * 0.5] {
            let probe = prober.probe(rate, DecayRate(gamma))?;
            match probe.verdict {
                Verdict::Certified => {
                    best = Some((gamma, probe));
                    break;
                }
                Verdict::NotCertified => {
                    hi = gamma;
                    last = Some((gamma, probe));
                    break;
                }
                Verdict::Unknown => last = Some((gamma, probe)),
            }
        }
        let total = ((1.0 / tol).log2().ceil() as usize).max(1) + 1;
        'bisect: for k in 0..=60 {
            let Some((lo, _)) = &best else { break };
            let lo = *lo;
            if hi - lo <= tol * hi || prober.exhausted {
                break;
            }
            progress(Progress::new(
                (k as f64 / total as f64).min(0.99),
                format!("γ ∈ [{lo:.5}, {hi:.5}]"),
            ));
            for f in PROBE_FRACTIONS {
                let gamma = lo + f * (hi - lo);
                let probe = prober.probe(rate, DecayRate(gamma))?;
                match probe.verdict {
                    Verdict::Certified => {
                        best = Some((gamma, probe));
                        continue 'bisect;
                    }
                    Verdict::NotCertified => {
                        hi = gamma;
                        last = Some((gamma, probe));
                        continue 'bisect;
                    }
                    Verdict::Unknown => {}
                }
            }
            break; // no verdict anywhere in the bracket: it is reported as it stands
        }
    }
    progress(Progress::new(1.0, "done"));
    let stopped = prober.stopped();
    let decay_rate_max = best.as_ref().map(|(g, _)| *g);
    let decay_rate_bracket = decay_rate_max.map(|g| [g, hi]);
    let (gamma, probe) = match (best, last) {
        (Some(b), _) => b,
        (None, Some(l)) => l,
        (None, None) => {
            // λ ≤ 2 max Re eig 𝔄: no γ > 0 is possible; solve once at a tiny γ for the record.
            let g = 1e-6;
            (g, prober.probe(rate, DecayRate(g))?)
        }
    };
    Ok(MaxDecayReport {
        design: report(design, probe.attempt, rate, DecayRate(gamma), probe.margin)?.0,
        decay_rate_max,
        decay_rate_bracket,
        necessary_decay_rate: upper,
        stopped,
        steps: prober.steps,
    })
}

/// The CLI's `min-rate` answer: the design at λ_min(γ).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MinRateReport {
    #[serde(flatten)]
    pub design: SynthesisReport,
    /// Smallest λ certified by the search (None when none up to the search cap certifies).
    pub sampling_rate_min: Option<f64>,
    /// [largest λ below it found not certified (or the proven lower bound), smallest
    /// certified]: where the LMI's λ_min lies, as far as this solver can tell.
    pub sampling_rate_bracket: Option<[f64; 2]>,
    /// A proven lower bound on the LMI's λ_min: the bound from all the modes of 𝔄
    /// (docs/math.md §7; for p = 1 the LMI's infimum), or for p = 1 the dual objective of
    /// the single SDP when that is larger.
    pub sampling_rate_lower_bound: f64,
    /// γ + 2 max Re eig 𝔄: no observer of this structure does with less (docs/math.md §7).
    pub necessary_sampling_rate: f64,
    pub method: MinRateMethod,
    /// Present when the search stopped at its work limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    pub steps: Vec<BisectionStep>,
}

/// How the search for λ_min was started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MinRateMethod {
    /// p = 1: the single SDP of docs/math.md §6 gives a lower bound (its dual objective) and
    /// a first candidate; a certified bisection decides.
    #[serde(rename = "single SDP bound (p = 1), certified bisection")]
    SingleSdp,
    /// p = 1: LMI (23)'s infimum in closed form from the modes of 𝔄 (docs/math.md §7) is
    /// the lower end, and a probe 4 tolerances above it certified: no SDP.
    #[serde(rename = "closed-form infimum (p = 1), certified bisection")]
    ModeBound,
    /// p > 1: LMI (23)'s infimum from a generalized eigenvalue problem on the unstable
    /// subspace of 𝔄_γ (docs/math.md §7), refuted just below by a checked certificate, is the
    /// lower end, and a probe tol/4 above it (or the one that closes the bracket) certified.
    #[serde(rename = "infimum by generalized eigenvalues (p > 1), one certified probe")]
    Infimum,
    /// A certified bisection from the necessary bound.
    #[serde(rename = "bisection")]
    Bisection,
}

impl std::fmt::Display for MinRateMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MinRateMethod::SingleSdp => "single SDP bound (p = 1), certified bisection",
            MinRateMethod::ModeBound => "closed-form infimum (p = 1), certified bisection",
            MinRateMethod::Infimum => {
                "infimum by generalized eigenvalues (p > 1), one certified probe"
            }
            MinRateMethod::Bisection => "bisection",
        })
    }
}

/// A p > 1 search from LMI (23)'s refuted infimum first probes (1 + this·tol) times it.
const INFIMUM_PROBE_OFFSET: f64 = 0.25;

/// With the dual bound but no coordinates of the single SDP's optimum (posed in the design's
/// coordinates), the first probe of a p = 1 search is at (1 + this·tol) times its optimum.
const FIRST_CANDIDATE_OFFSET: f64 = 4.0;

/// A p = 1 search probes the λ that closes its bracket at once when the ladder left it at
/// most this many tolerances wide.
const CLOSING_BRACKET: f64 = 16.0;

/// The λ that closes a bracket [lo, λ] at once: λ − lo just within tol·λ.
fn closing_rate(lo: f64, tol: f64) -> f64 {
    lo / (1.0 - tol) * (1.0 - 1e-12)
}

/// The lower end a p = 1 search tries when the single SDP gave its optimum λ* but no dual
/// bound: just below λ*, which stopped at a duality gap of ~1e-8.
fn unbounded_base(star: f64) -> f64 {
    star * (1.0 - 1e-6)
}

/// Probes of a min-rate search's bisection and descent, at most.
const MAX_BISECTION_PROBES: usize = 120;

/// Largest λ tried before declaring γ out of reach.
const MAX_SAMPLING_RATE: f64 = 1e6;

/// λ_min(γ) for a prepared LMI by a certified bisection on λ: feasibility is monotone in λ;
/// a step moves the bracket only with a verdict. The bracket starts at a proven lower bound
/// (γ + 2 max Re eig 𝔄, or for p = 1 the single SDP's dual objective) and at a certified λ
/// found above it. Once the bracket is tight, 0.99·λ_min is probed: if it certifies (the
/// certificate flips near the boundary), the search goes on below it.
pub(crate) fn min_rate_with(
    lmi: &ObserverLmi,
    design: &Design,
    decay: DecayRate,
    margin: f64,
    cancel: &CancelToken,
) -> Result<MinRateReport> {
    Ok(min_rate_search(
        lmi,
        design,
        decay,
        margin,
        cancel,
        crate::limits::MAX_SEARCH_WORK,
        Start::FromInfimum,
    )?
    .0)
}

/// Where a p > 1 min-rate search starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Start {
    /// From LMI (23)'s refuted infimum (`infimum.rs`), falling back to the bisection.
    FromInfimum,
    /// The bisection from the necessary bound alone: the path of a search whose probes
    /// above the infimum do not certify, which its tests reach directly.
    #[cfg_attr(not(test), allow(dead_code))]
    Bisection,
}

/// [`min_rate_with`], with the certified point (P1, P2, Q̄, R̄) at λ_min when there is one.
fn min_rate_search(
    lmi: &ObserverLmi,
    design: &Design,
    decay: DecayRate,
    margin: f64,
    cancel: &CancelToken,
    work: f64,
    start: Start,
) -> Result<(MinRateReport, Option<crate::lmi::LmiUnknowns>)> {
    let tol = BISECTION_TOLERANCE;
    let necessary = lmi.necessary_sampling_rate(decay);
    // λ > max(max t_i, Σ t_i / p) over the modes of 𝔄 (docs/math.md §7): a theorem; for
    // p = 1 the infimum of LMI (23) itself.
    let floor = lmi.mode_bound(decay);
    let mut prober = Prober::new(lmi, margin, cancel, work);
    let mut method = MinRateMethod::Bisection;
    // The single SDP's bound holds in exact arithmetic; the solver's dual objective is only
    // as good as its dual feasibility, so a certified point below it withdraws it (below).
    let mut proven = necessary;
    let mut candidate = None;
    // p = 1: the infimum is known, and LMI (23)'s margin and normalization ask a little more
    // (Example 1: λ_min is certified 10⁻³ above it). A probe 4 tolerances above it, in the
    // design's coordinates, certified at every γ of Example 1's curve; the search then starts from
    // the infimum and needs no SDP (next, the probe that closes the bracket, in that point's
    // coordinates). Where it does not certify (the margin asks more: `example2`, 0.7 % above
    // the infimum, and the ramp), the search is the one it was before this probe, from the
    // single SDP's optimum and coordinates: near such a boundary verdicts flip, and a search
    // from this probe's lower end gave worse answers (`example2`'s 25-point curve: 14 of 25
    // λ_min higher by up to 0.9 %, 6 lower, 359 solves against 258).
    let mut failed_first_probe = None;
    let mut first_probe = None;
    if design.dims.outputs == 1 {
        let rate = floor * (1.0 + FIRST_CANDIDATE_OFFSET * tol) + 1e-9;
        let probe = prober.probe(SamplingRate(rate), decay)?;
        if probe.verdict == Verdict::Certified {
            method = MinRateMethod::ModeBound;
            candidate = Some(floor);
            proven = floor;
            first_probe = Some((rate, probe));
        } else if probe.verdict == Verdict::NotCertified {
            failed_first_probe = Some(rate);
        }
    }
    // p > 1: LMI (23)'s infimum from the generalized eigenvalue problem on the unstable
    // subspace of 𝔄_γ, refuted just below by a checked certificate (`infimum.rs`, docs/math.md
    // §7). Probes at tol/4 above that lower end and then at the λ that closes the bracket,
    // each posed in the coordinates of the regularized Riccati point at its λ: on
    // `two-output`'s 10-point curve the first certified at every γ, in 7–8 iterations, where
    // the bisection from the necessary bound took 17–27 solves a point through the stall
    // band near λ_min. Where neither certifies, the search is the one it was before, in the
    // design's coordinates, and a probe that did not certify only bounds its bracket.
    if design.dims.outputs > 1
        && start == Start::FromInfimum
        && let Some(inf) = infimum_of(lmi, decay)?
        && let Some(lower) = inf.lower
    {
        let lower = lower.max(floor);
        for rate in [
            lower * (1.0 + INFIMUM_PROBE_OFFSET * tol),
            closing_rate(lower, tol),
        ] {
            let Some(frame) = riccati_frame(lmi, &inf, SamplingRate(rate), decay) else {
                continue;
            };
            prober.frame = Some(frame);
            let probe = prober.probe(SamplingRate(rate), decay)?;
            if probe.verdict == Verdict::Certified {
                method = MinRateMethod::Infimum;
                proven = lower;
                first_probe = Some((rate, probe));
                break;
            }
            prober.frame = None;
            if probe.verdict == Verdict::NotCertified {
                failed_first_probe = Some(rate);
            }
        }
    }
    // Nothing is probed below this: the theorem on the fast paths; the necessary bound
    // otherwise, as before.
    let descent_floor = proven;
    if design.dims.outputs == 1 && method != MinRateMethod::ModeBound {
        let (bound, report, point) = lmi.min_rate_lower_bound(decay)?;
        if let Some(star) = report
            .objective
            .filter(|v| *v > 0.0 && report.claims_solution())
        {
            method = MinRateMethod::SingleSdp;
            candidate = Some(star);
            // The single SDP's optimum lies on the boundary the search brackets: posed in
            // its coordinates, the probes near λ_min converge in 7–8 iterations where the
            // design's take 16–18, and certify at 1 + tol where the design's do not
            // (Example 1). Its points are checked in the design's coordinates as always.
            if let Some(u) = &point {
                prober.frame = lmi.in_coordinates_near(u);
            }
        }
        if let Some(b) = bound {
            proven = proven.max(b);
        }
    }
    // lo: the largest λ known not to certify (a proven bound or a probe); hi: certified.
    let mut lo = proven;
    let mut best: Option<(f64, Probe)> = None;
    let consider = |rate: f64, probe: Probe, lo: &mut f64, best: &mut Option<(f64, Probe)>| {
        match probe.verdict {
            Verdict::Certified if best.as_ref().is_none_or(|(b, _)| rate < *b) => {
                *best = Some((rate, probe))
            }
            Verdict::NotCertified if best.as_ref().is_none_or(|(b, _)| rate < *b) => {
                *lo = lo.max(rate)
            }
            _ => {}
        }
    };
    if let Some((rate, probe)) = first_probe {
        consider(rate, probe, &mut lo, &mut best);
    }
    // A certified λ: just above the single SDP's optimum, then geometrically upward (×8).
    // Posed in the single SDP's coordinates, the first probe is the one that closes the
    // bracket at once, at base/(1 − tol): base is the dual bound, or without a usable one
    // (the solve ended `AlmostSolved`, or its bound lies below λ⋆(1 − tol)) λ⋆ itself, which
    // probes below then confirm. Without those coordinates (the design's), a probe at
    // 1 + tol almost never certifies (Example 1, the single SDP asks no margin), so with the
    // bound the first probe is at 1 + 4·tol; without it the probe at 1 + tol is kept: not
    // certified, it is the lower end.
    let framed = prober.frame.is_some();
    let mut closed_from_the_optimum = false;
    if let Some(star) = candidate
        && best.is_none()
    {
        let bounded = proven >= star * (1.0 - tol);
        let mut delta = if bounded && !framed {
            FIRST_CANDIDATE_OFFSET * tol
        } else {
            tol
        };
        for rung in 0..4 {
            let rate = if rung == 0 && framed {
                closing_rate(if bounded { lo } else { unbounded_base(star) }, tol)
            } else {
                star * (1.0 + delta) + 1e-9
            };
            let probe = prober.probe(SamplingRate(rate), decay)?;
            let done = probe.verdict == Verdict::Certified;
            consider(rate, probe, &mut lo, &mut best);
            if done {
                closed_from_the_optimum = rung == 0 && framed && !bounded;
                break;
            }
            delta *= 8.0;
        }
    }
    // p = 1 without a usable dual bound, certified at base/(1 − tol) in the single SDP's
    // coordinates: the bracket's lower end is sought downward from base, by base itself and
    // then 8 and 64 tolerances below, until one does not certify, instead of by bisection
    // from the necessary bound (Example 1, γ = 0.045: one probe where the bisection took
    // six). Below the boundary the design's coordinates prove infeasibility, where a
    // certified point's fail numerically (15 iterations, against 11 lost and then 16).
    if let Some(star) = candidate
        && closed_from_the_optimum
    {
        let base = unbounded_base(star);
        for below in [base, base * (1.0 - 8.0 * tol), base * (1.0 - 64.0 * tol)] {
            if below <= lo || prober.exhausted {
                break;
            }
            let probe = prober.probe_in_design_coordinates(SamplingRate(below), decay)?;
            let certified = probe.verdict == Verdict::Certified;
            consider(below, probe, &mut lo, &mut best);
            if !certified {
                break;
            }
        }
    }
    if best.is_none() {
        let mut hi = (2.0 * lo).max(lo + 1.0);
        while hi <= MAX_SAMPLING_RATE && !prober.exhausted {
            let probe = prober.probe(SamplingRate(hi), decay)?;
            let done = probe.verdict == Verdict::Certified;
            consider(hi, probe, &mut lo, &mut best);
            if done {
                break;
            }
            hi *= 2.0;
        }
    }
    // p = 1, when the ladder's first rungs bracket λ_min (the lower end the single SDP's
    // bound or a probe at 1 + tol, a certified point at most 16·tol above, and the next
    // solves posed in that point's coordinates): first the λ that closes the bracket at
    // once, lo/(1 − tol). In the design's coordinates it certified at every γ of Example 1
    // (the bisection's midpoints all did, ending there anyway); posed in the single SDP's,
    // the first probe already is this λ, and this is skipped. When it does not certify, it
    // is the lower end and the bisection goes on. Where the single SDP's optimum is far
    // below λ_min (the ramp), the bracket is wide and this is skipped too.
    if candidate.is_some()
        && let Some(hi) = best.as_ref().map(|(r, _)| *r)
    {
        let closing = closing_rate(lo, tol);
        let width = hi - lo;
        if closing < hi && width > tol * hi.max(decay.get()) && width <= CLOSING_BRACKET * tol * hi
        {
            let probe = prober.probe(SamplingRate(closing), decay)?;
            consider(closing, probe, &mut lo, &mut best);
        }
    }
    // The bisection while the solver gives verdicts; then a descent from the answer in
    // steps of 1 % (doubling while they certify, back to 1 % when one does not), which ends
    // only when 0.99·λ_min has been probed and does not certify. Unknown regions and flips
    // near the boundary cannot hide a certifiable λ more than 1 % below the answer.
    let mut budget = MAX_BISECTION_PROBES;
    let bisect = |lo: &mut f64,
                  best: &mut Option<(f64, Probe)>,
                  prober: &mut Prober,
                  budget: &mut usize|
     -> Result<()> {
        while let Some(hi) = best.as_ref().map(|(r, _)| *r) {
            // Relative to hi, but not below tol·γ: with lo = 0 (a bound γ + 2 max Re eig 𝔄
            // ≤ 0) a purely relative test would halve hi until it underflows.
            if hi - *lo <= tol * hi.max(decay.get()) || *budget == 0 || prober.exhausted {
                break;
            }
            let mut verdict = Verdict::Unknown;
            for f in PROBE_FRACTIONS {
                let rate = *lo + f * (hi - *lo);
                *budget = budget.saturating_sub(1);
                let probe = prober.probe(SamplingRate(rate), decay)?;
                verdict = probe.verdict;
                consider(rate, probe, lo, best);
                if verdict != Verdict::Unknown {
                    break;
                }
            }
            if verdict == Verdict::Unknown {
                break; // no verdict anywhere in the bracket: the descent takes over
            }
        }
        Ok(())
    };
    bisect(&mut lo, &mut best, &mut prober, &mut budget)?;
    let mut step = 0.01;
    let mut out_of_probes = false;
    while let Some(hi) = best.as_ref().map(|(r, _)| *r) {
        let below = hi * (1.0 - step);
        if below <= descent_floor || prober.exhausted {
            break;
        }
        if budget == 0 {
            out_of_probes = true;
            break;
        }
        budget -= 1;
        // The last step, 1 % below the answer, is what `synth` does there (below = 0.99·hi
        // exactly), so `synth` 1 % below λ_min never certifies what this search did not.
        let probe = if step <= 0.01 {
            prober.synth_check(SamplingRate(below), decay)?
        } else {
            prober.probe(SamplingRate(below), decay)?
        };
        if probe.verdict == Verdict::Certified {
            // The bracket's lower end was a flip, or the single SDP's bound too optimistic.
            if below < proven {
                proven = descent_floor;
            }
            lo = prober
                .steps
                .iter()
                .filter(|s| s.verdict == Verdict::NotCertified && s.sampling_rate < below)
                .map(|s| s.sampling_rate)
                .fold(proven, f64::max);
            consider(below, probe, &mut lo, &mut best);
            step = (step * 2.0).min(0.5);
            if lo > 0.0 && below - lo > tol * below {
                bisect(&mut lo, &mut best, &mut prober, &mut budget)?;
                step = 0.01;
            }
        } else if step > 0.01 {
            step = 0.01;
        } else {
            consider(below, probe, &mut lo, &mut best);
            break;
        }
    }
    let sampling_rate_min = best.as_ref().map(|(r, _)| *r);
    // The first probe's verdict, unused by the search from the single SDP, still bounds
    // the bracket it reports.
    if let (Some(f), Some(m)) = (failed_first_probe, sampling_rate_min)
        && f < m
    {
        lo = lo.max(f);
    }
    let sampling_rate_bracket = sampling_rate_min.map(|r| [lo.min(r), r]);
    let (rate, probe) = match best {
        Some(b) => b,
        None => {
            let r = MAX_SAMPLING_RATE;
            (r, prober.probe(SamplingRate(r), decay)?)
        }
    };
    let unknowns = if probe.attempt.certified {
        probe.attempt.unknowns.clone()
    } else {
        None
    };
    let r = MinRateReport {
        design: report(
            design,
            probe.attempt,
            SamplingRate(rate),
            decay,
            probe.margin,
        )?
        .0,
        sampling_rate_min,
        sampling_rate_bracket,
        sampling_rate_lower_bound: proven.max(floor),
        necessary_sampling_rate: necessary,
        method,
        // Out of probes, the bisection or the descent below the answer did not finish: the
        // answer is not checked 1 % below (fuzz seed 1005805, entries of 10⁷: 125 steps, and
        // `synth` certified 0.99·λ_min), which the report must say.
        stopped: prober.stopped().or_else(|| {
            out_of_probes.then(|| {
                format!(
                    "the search stopped at its limit of {MAX_BISECTION_PROBES} bisection probes: its bracket is as far as it got"
                )
            })
        }),
        steps: prober.steps,
    };
    Ok((r, unknowns))
}

/// λ_min(γ) for a design.
pub fn min_rate(
    design: &Design,
    decay: DecayRate,
    margin: f64,
    cancel: &CancelToken,
) -> Result<MinRateReport> {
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
    /// Where the point's own search placed λ_min ([not certified, certified]).
    pub sampling_rate_bracket: Option<[f64; 2]>,
    /// The index of the larger γ whose certified design also certifies this γ at a lower λ
    /// (LMI (23) is monotone in γ), when the curve was repaired with it.
    pub repaired_from: Option<usize>,
    /// Present when this point's search stopped at its share of the curve's work limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    pub solves: usize,
    /// `curve --optimized`: a λ at which an observer optimized for the exact rate reaches γ
    /// (between the bound and the LMI's λ_min; docs/math.md §12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling_rate_min_optimized: Option<f64>,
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

/// One point's search, kept for the repair.
struct PointSearch {
    point: CurvePoint,
    unknowns: Option<crate::lmi::LmiUnknowns>,
    margin: f64,
}

/// One point's search as it travels between workers (the browser's pool searches the points
/// of one curve in several Web Workers, then one of them assembles it): the certified point
/// (P1, P2, Q̄, R̄) as rows, exact for every f64.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CurvePointSearch {
    /// The point's index on the grid.
    pub index: usize,
    pub point: CurvePoint,
    /// P1, P2, Q̄, R̄ where the search certified a point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unknowns: Option<[crate::scenario::Rows; 4]>,
    pub margin: f64,
}

impl CurvePointSearch {
    fn of(index: usize, s: PointSearch) -> Self {
        Self {
            index,
            point: s.point,
            unknowns: s.unknowns.map(|u| {
                [
                    rows_of(&u.p1),
                    rows_of(&u.p2),
                    rows_of(&u.q_bar),
                    rows_of(&u.r_bar),
                ]
            }),
            margin: s.margin,
        }
    }

    fn search(self) -> Result<PointSearch> {
        // Rows that came through a message: refused, not indexed, when they are ragged.
        fn matrix_of(rows: &Rows, what: &str) -> Result<DMatrix<f64>> {
            let cols = rows.first().map_or(0, Vec::len);
            if rows.iter().any(|r| r.len() != cols) {
                return Err(CoreError::invalid(what, "rows of different lengths"));
            }
            Ok(crate::scenario::matrix_of(rows))
        }
        let unknowns = match self.unknowns {
            Some([p1, p2, q_bar, r_bar]) => Some(crate::lmi::LmiUnknowns {
                p1: matrix_of(&p1, "unknowns.P1")?,
                p2: matrix_of(&p2, "unknowns.P2")?,
                q_bar: matrix_of(&q_bar, "unknowns.Q_bar")?,
                r_bar: matrix_of(&r_bar, "unknowns.R_bar")?,
            }),
            None => None,
        };
        Ok(PointSearch {
            point: self.point,
            unknowns,
            margin: self.margin,
        })
    }
}

/// The λ(γ) curve on a uniform γ grid (ends included): each point is searched on its own (in
/// parallel on `threads` threads, results independent of the count), then the curve is
/// repaired deterministically. A design certified at (λ_j, γ_j) certifies every γ_i ≤ γ_j at
/// λ_j (the same point, rechecked by eigenvalues), so λ_min(γ_i) ≤ min over j ≥ i of λ_j.
pub fn curve(
    design: &Design,
    grid: DecayGrid,
    margin: f64,
    threads: usize,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<CurveReport> {
    let indices: Vec<usize> = (0..grid.points).collect();
    let searches = curve_points(design, grid, margin, &indices, threads, cancel, progress)?;
    assemble_curve(design, grid, margin, searches)
}

/// The searches of the points `indices` of a curve, each exactly as [`curve`] searches it
/// (its own share of the curve's budget, nothing shared between points): any partition of
/// the grid gives the same searches, so a pool of workers gives the same curve as one.
pub fn curve_points(
    design: &Design,
    grid: DecayGrid,
    margin: f64,
    indices: &[usize],
    threads: usize,
    cancel: &CancelToken,
    progress: &mut dyn FnMut(Progress),
) -> Result<Vec<CurvePointSearch>> {
    let lmi = ObserverLmi::new(design);
    let points = grid.points;
    let values = grid.values();
    if let Some(bad) = indices.iter().find(|k| **k >= points) {
        return Err(CoreError::invalid(
            "indices",
            format!("point {bad} of a {points}-point curve"),
        ));
    }
    // Each point its share of the curve's budget: the answer must not depend on the threads.
    let work = (crate::limits::MAX_CURVE_WORK / points as f64).min(crate::limits::MAX_SEARCH_WORK);
    let mut done = 0usize;
    let total = indices.len();
    let results = crate::parallel::map_indexed(
        total,
        threads,
        |slot| {
            cancel.check()?;
            let k = indices[slot];
            let (r, unknowns) = min_rate_search(
                &lmi,
                design,
                DecayRate(values[k]),
                margin,
                cancel,
                work,
                Start::FromInfimum,
            )?;
            let solves = r.steps.iter().map(|s| 1 + s.retries).sum::<usize>()
                + usize::from(r.method == MinRateMethod::SingleSdp);
            let feasible = r.design.feasible;
            Ok(CurvePointSearch::of(
                k,
                PointSearch {
                    point: CurvePoint {
                        decay_rate: values[k],
                        sampling_rate_min: r.sampling_rate_min,
                        ms_decay_rate: r.design.ms_decay_rate,
                        necessary_sampling_rate: r.necessary_sampling_rate,
                        sampling_rate_bracket: r.sampling_rate_bracket,
                        repaired_from: None,
                        stopped: r.stopped.clone(),
                        solves,
                        sampling_rate_min_optimized: None,
                    },
                    unknowns,
                    margin: if feasible { r.design.margin } else { margin },
                },
            ))
        },
        &mut |_, r: &Result<CurvePointSearch>| {
            done += 1;
            if let Ok(s) = r {
                let p = &s.point;
                progress(Progress::new(
                    done as f64 / total.max(1) as f64,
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
    results.into_iter().collect()
}

/// The curve from the searches of all its points (in any order, each index once): the
/// deterministic repair of [`curve`].
pub fn assemble_curve(
    design: &Design,
    grid: DecayGrid,
    margin: f64,
    mut searches: Vec<CurvePointSearch>,
) -> Result<CurveReport> {
    searches.sort_by_key(|s| s.index);
    let complete =
        searches.len() == grid.points && searches.iter().enumerate().all(|(k, s)| s.index == k);
    if !complete {
        return Err(CoreError::invalid(
            "searches",
            format!(
                "a {}-point curve needs each point's search once; got {} searches",
                grid.points,
                searches.len()
            ),
        ));
    }
    let lmi = ObserverLmi::new(design);
    let mut searches = searches
        .into_iter()
        .map(CurvePointSearch::search)
        .collect::<Result<Vec<_>>>()?;
    repair(&lmi, design, &mut searches)?;
    Ok(CurveReport {
        points: searches.into_iter().map(|s| s.point).collect(),
        margin,
        normalization: NORMALIZATION.to_string(),
    })
}

/// λ_min(γ_i) ≤ min over j ≥ i of the certified λ_j: from the largest γ down, a point whose
/// λ exceeds a later point's takes that point's design when it certifies γ_i there.
fn repair(lmi: &ObserverLmi, design: &Design, searches: &mut [PointSearch]) -> Result<()> {
    let mut best: Option<usize> = None;
    for i in (0..searches.len()).rev() {
        let own = searches[i].point.sampling_rate_min;
        if let Some(j) = best {
            let (lj, uj, mj) = (
                searches[j].point.sampling_rate_min,
                searches[j].unknowns.clone(),
                searches[j].margin,
            );
            if let (Some(lj), Some(u)) = (lj, uj)
                && own.is_none_or(|li| lj < li)
            {
                let gamma = DecayRate(searches[i].point.decay_rate);
                let rechecked = lmi.check_point(u, dummy_report(), SamplingRate(lj), gamma, mj)?;
                if rechecked.certified {
                    let exact = match &rechecked.observer {
                        Some((q, w)) => Some(exact_rates(design, q, w, SamplingRate(lj))?),
                        None => None,
                    };
                    let origin = searches[j].point.repaired_from.unwrap_or(j);
                    let p = &mut searches[i].point;
                    p.sampling_rate_min = Some(lj);
                    p.ms_decay_rate = exact.map(|e| e.ms_decay_rate);
                    p.repaired_from = Some(origin);
                    searches[i].unknowns = rechecked.unknowns;
                    searches[i].margin = mj;
                }
            }
        }
        let lam = searches[i].point.sampling_rate_min;
        if lam.is_some()
            && best.is_none_or(|b| {
                lam < searches[b].point.sampling_rate_min
                    || searches[b].point.sampling_rate_min.is_none()
            })
        {
            best = Some(i);
        }
    }
    Ok(())
}

/// The report of a probe the work budget did not allow.
fn unsolved_report() -> SolverReport {
    SolverReport {
        status: SolverStatus::Unsolved,
        ..dummy_report()
    }
}

/// The report attached to a recheck that solved nothing.
fn dummy_report() -> SolverReport {
    SolverReport {
        solver: crate::sdp::SOLVER_NAME.into(),
        solver_version: crate::sdp::SOLVER_VERSION.into(),
        status: SolverStatus::Solved,
        iterations: 0,
        primal_residual: None,
        dual_residual: None,
        objective: None,
        dual_objective: 0.0,
        solve_time: 0.0,
        linear_solver: None,
        termination: crate::sdp::Termination::Converged,
    }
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

    /// For p = 1 the search starts from LMI (23)'s infimum in closed form, Σ (γ + 2 Re μ)
    /// over the modes μ of 𝔄 with γ + 2 Re μ > 0 (Example 1: 1.6 + 3γ): two probes, no SDP.
    /// The first, 4 tolerances above it in the design's coordinates, certifies; the second
    /// closes the bracket at bound/(1 − tol) in that point's coordinates and certifies too.
    /// Synth's check 1 % below is not run: it lies below the theorem. (From the single SDP
    /// the search took three solves and ended 4·10⁻⁴ higher; at γ = 0.045, where that SDP
    /// ends `AlmostSolved`, four.)
    #[test]
    fn example1_min_rate_from_the_closed_form_infimum_takes_two_probes() {
        let d = example1();
        for gamma in [0.045, 0.1] {
            let r = min_rate(&d, DecayRate(gamma), 1e-3, &CancelToken::new()).expect("runs");
            assert_eq!(r.method, MinRateMethod::ModeBound, "γ = {gamma}");
            let infimum = 1.6 + 3.0 * gamma;
            let bound = r.sampling_rate_lower_bound;
            assert!(
                (bound - infimum).abs() <= 1e-8 * infimum,
                "{bound} vs {infimum}"
            );
            let lambda_min = r.sampling_rate_min.expect("certified");
            assert_eq!(r.sampling_rate_bracket, Some([bound, lambda_min]));
            assert!(lambda_min - bound <= BISECTION_TOLERANCE * lambda_min);
            assert_eq!(r.steps.len(), 2, "{:?}", r.steps);
            assert!(r.steps.iter().all(|s| s.certified), "{:?}", r.steps);
            assert_eq!(r.steps[1].sampling_rate, lambda_min, "the closing λ");
            assert!(
                0.99 * lambda_min < bound,
                "synth's check lies below the theorem"
            );
            assert!(r.design.verified);
        }
    }

    /// Where the probe above the closed-form infimum does not certify (`example2`, whose
    /// margin asks 0.7 % more at γ = 0.02), the search from the single SDP runs as it did
    /// without that probe; the probe still bounds the reported bracket, and the reported
    /// lower bound is the infimum, far above the necessary bound.
    #[test]
    fn example2_min_rate_falls_back_to_the_single_sdp_with_the_infimum_as_lower_bound() {
        let (_, m) = Scenario::from_json(include_str!("../../../assets/presets/example2.json"))
            .expect("preset");
        let d = crate::design::design(&m).expect("design");
        let r = min_rate(&d, DecayRate(0.02), 1e-3, &CancelToken::new()).expect("runs");
        assert_eq!(r.method, MinRateMethod::SingleSdp);
        let first = &r.steps[0];
        assert!(!first.certified);
        let bound = r.sampling_rate_lower_bound;
        assert!(
            (first.sampling_rate - bound * (1.0 + FIRST_CANDIDATE_OFFSET * BISECTION_TOLERANCE))
                .abs()
                < 1e-6
        );
        assert!(bound > r.necessary_sampling_rate + 0.4, "{bound}");
        let [lo, hi] = r.sampling_rate_bracket.expect("a bracket");
        assert!(
            bound <= lo && first.sampling_rate <= lo && lo <= hi,
            "[{lo}, {hi}]"
        );
        assert!(r.design.verified);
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

    /// From LMI (23)'s infimum, refuted just below (infimum.rs), one probe posed in the
    /// Riccati point's coordinates certifies within tol/4 of it.
    #[test]
    fn two_output_min_rate_from_the_refuted_infimum_takes_one_probe() {
        let (_, m) = Scenario::from_json(include_str!("../../../assets/presets/two-output.json"))
            .expect("preset");
        let d = crate::design::design(&m).expect("design");
        for g in [0.02, 0.1133, 0.3] {
            let r = min_rate(&d, DecayRate(g), m.margin, &CancelToken::new()).expect("runs");
            assert_eq!(r.method, MinRateMethod::Infimum, "γ = {g}: {:#?}", r.steps);
            assert_eq!(r.steps.len(), 1, "{:#?}", r.steps);
            // The lower end is the infimum 1 + 4γ refuted 10⁻⁶ below it (infimum.rs).
            let infimum = 1.0 + 4.0 * g;
            let [lo, hi] = r.sampling_rate_bracket.expect("bracket");
            assert!((lo / infimum - 1.0).abs() <= 2e-6, "{lo}");
            assert_eq!(r.sampling_rate_lower_bound, lo);
            let lam = r.sampling_rate_min.expect("certified");
            assert_eq!(hi, lam);
            assert!(lam <= lo * (1.0 + INFIMUM_PROBE_OFFSET * BISECTION_TOLERANCE) * (1.0 + 1e-12));
            assert!(r.design.feasible && r.design.verified);
        }
    }

    /// The bisection (`Start::Bisection`) on `two-output` at γ = 0.1133 meets the stall band
    /// below λ_min ≈ 1.454: a probe there fails with every retry, and from then on only the
    /// retry in the design's coordinates (the one that proves infeasibility there) is tried,
    /// so no second probe runs all three.
    #[test]
    fn two_output_bisection_runs_the_full_round_of_retries_on_one_fruitless_probe_only() {
        let (_, m) = Scenario::from_json(include_str!("../../../assets/presets/two-output.json"))
            .expect("preset");
        let d = crate::design::design(&m).expect("design");
        let (r, _) = min_rate_search(
            &ObserverLmi::new(&d),
            &d,
            DecayRate(0.1133),
            m.margin,
            &CancelToken::new(),
            crate::limits::MAX_SEARCH_WORK,
            Start::Bisection,
        )
        .expect("runs");
        assert_eq!(r.method, MinRateMethod::Bisection);
        let (probes, synth_check) = r.steps.split_at(r.steps.len() - 1);
        let full_rounds: Vec<usize> = (0..probes.len())
            .filter(|&k| probes[k].verdict == Verdict::Unknown && probes[k].retries == 3)
            .collect();
        assert_eq!(full_rounds.len(), 1, "{:#?}", r.steps);
        let fruitless = full_rounds[0];
        assert!(
            probes[fruitless + 1..].iter().all(|s| s.retries <= 1),
            "{:#?}",
            r.steps
        );
        assert!(synth_check[0].sampling_rate < 0.995 * r.sampling_rate_min.expect("certified"));
        assert!(r.design.verified);
    }
}
