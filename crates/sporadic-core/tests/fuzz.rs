//! A fuzz / property harness over whole scenarios: random plants and exosystems, degenerate
//! ones (zero, huge and tiny entries, resonant and Jordan exosystems, uncontrollable plants,
//! integrator chains) and mutated preset files, each run through
//! parse → validate → check → synth → bisections → verify → simulate with small budgets.
//!
//! Asserted for every case: no panic; errors are input errors (a named field) or, never,
//! internal ones; no non-finite number in any answer; consistent claims (a feasible design's
//! exact rate ≥ γ; λ_min ≥ the necessary bound; no certified probe below λ_min; synth at
//! 0.99·λ_min not certified; identical Monte-Carlo for 1 and 2 threads); bounded work as
//! counted (solves per search, samples per run), never wall time.
//!
//! `cargo test` runs a few hundred cases. The long campaign is opt-in:
//!
//!     SPORADIC_FUZZ_CASES=100000 cargo test --release -p sporadic-core --test fuzz -- \
//!         --ignored fuzz_campaign --nocapture
//!
//! and prints its figures (cases, how many reached synthesis and the searches, findings by
//! class, time). A finding prints the case's seed: `SPORADIC_FUZZ_SEED=… SPORADIC_FUZZ_CASES=1`
//! replays it.

mod common;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use serde_json::{Value, json};
use sporadic_core::finite::first_non_finite;
use sporadic_core::job::{Job, JobOutput, assemble_simulation, run, simulation_share};
use sporadic_core::synthesis::Verdict;
use sporadic_core::{CancelToken, CoreError, ErrorKind, Scenario, SimulationOverrides};

/// Deterministic random source of one case.
struct Gen(ChaCha8Rng);

impl Gen {
    fn new(seed: u64) -> Self {
        Self(ChaCha8Rng::seed_from_u64(seed))
    }
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n as u64) as usize
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn log_range(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    /// An entry: mostly moderate, sometimes zero, sometimes huge or tiny.
    fn entry(&mut self, degenerate: bool) -> f64 {
        let x = self.range(-3.0, 3.0);
        if !degenerate {
            return if self.chance(0.3) {
                0.0
            } else {
                (x * 4.0).round() / 4.0
            };
        }
        match self.below(6) {
            0 => 0.0,
            1 => x * 1e8,
            2 => x * 1e-8,
            3 => x.round(),
            _ => x,
        }
    }
    fn matrix(&mut self, r: usize, c: usize, degenerate: bool) -> Vec<Vec<f64>> {
        (0..r)
            .map(|_| (0..c).map(|_| self.entry(degenerate)).collect())
            .collect()
    }
}

/// A neutrally stable (or deliberately not) exosystem of the kinds regulation meets.
fn exosystem(g: &mut Gen, degenerate: bool) -> Vec<Vec<f64>> {
    let w = g.range(0.3, 3.0);
    match g.below(if degenerate { 7 } else { 4 }) {
        0 => vec![vec![0.0]],
        1 => vec![vec![0.0, w], vec![-w, 0.0]],
        2 => vec![vec![0.0, 1.0], vec![0.0, 0.0]],
        3 => vec![vec![0.0, w, 0.0], vec![-w, 0.0, 0.0], vec![0.0, 0.0, 0.0]],
        // Degenerate: a Jordan block of a harmonic (resonant with itself), a growing mode,
        // a triple integrator.
        4 => vec![
            vec![0.0, w, 1.0, 0.0],
            vec![-w, 0.0, 0.0, 1.0],
            vec![0.0, 0.0, 0.0, w],
            vec![0.0, 0.0, -w, 0.0],
        ],
        5 => vec![vec![0.2]],
        _ => vec![
            vec![0.0, 1.0, 0.0],
            vec![0.0, 0.0, 1.0],
            vec![0.0, 0.0, 0.0],
        ],
    }
}

/// A random or degenerate scenario as JSON.
fn generated(g: &mut Gen) -> Value {
    let degenerate = g.chance(0.3);
    let s = exosystem(g, degenerate);
    let q = s.len();
    // Sizes capped so that n = 2 (n_p + p d) stays near 8 (d ≤ q the internal model's order
    // per channel): small enough for a campaign of 10⁵ cases.
    let p = if q <= 1 && g.chance(0.5) { 2 } else { 1 };
    let np = 1 + g.below((4usize.saturating_sub(p * q)).max(1));
    let m = if g.chance(0.9) { p } else { 1 };
    let mut a = g.matrix(np, np, degenerate);
    if degenerate && g.chance(0.3) {
        // A chain of integrators.
        a = (0..np)
            .map(|i| {
                (0..np)
                    .map(|j| if j == i + 1 { 1.0 } else { 0.0 })
                    .collect()
            })
            .collect();
    }
    let mut b = g.matrix(np, m, degenerate);
    if degenerate && g.chance(0.2) {
        b = vec![vec![0.0; m]; np]; // uncontrollable
    }
    let horizon = [0.5, 1.0, 2.0][g.below(3)];
    let step = [0.01, 0.05][g.below(2)];
    let mut v = json!({
        "plant": {"A": a, "B": b, "E": g.matrix(np, q, degenerate),
                  "C": g.matrix(p, np, degenerate), "F": g.matrix(p, q, degenerate)},
        "exosystem": {"S": s},
        "sampling": {"rate": g.log_range(0.2, 50.0)},
        "synthesis": {"decay_rate": g.log_range(0.005, 3.0)},
        "design": {"control_decay": g.log_range(0.05, 3.0),
                   "estimation_decay": g.log_range(0.05, 3.0)},
        "simulation": {
            "horizon": horizon,
            "step": step,
            "paths": 1 + g.below(8),
            "seed": g.below(1000),
            "process": match g.below(5) {
                0 => json!({"kind": "periodic"}),
                1 => json!({"kind": "uniform"}),
                2 => json!({"kind": "erlang", "shape": 1 + g.below(4)}),
                3 => json!({"kind": "pareto", "shape": g.range(1.2, 4.0)}),
                _ => json!({"kind": "poisson"}),
            },
            "baseline": if g.chance(0.3) { "zoh" } else { "none" },
            "initial": {"x_p": vec![1.0; np], "w": vec![1.0; q]},
        }
    });
    if g.chance(0.2) {
        v["simulation"]["measurement_noise"] = json!(g.log_range(1e-4, 1.0));
    }
    v
}

/// A preset file with one mutation: values out of range or of the wrong type, keys removed or
/// unknown, a matrix resized, an object replaced by an array, the text truncated.
fn mutated(g: &mut Gen) -> String {
    let presets = [
        common::EXAMPLE1,
        common::EXAMPLE1_PUBLISHED,
        common::EXAMPLE2,
        common::EXAMPLE2_PUBLISHED,
        common::RAMP,
        common::TWO_OUTPUT_PRESET,
    ];
    let text = presets[g.below(presets.len())];
    if g.chance(0.1) {
        let cut = g.below(text.len());
        return text.chars().take(cut).collect();
    }
    let mut v: Value = serde_json::from_str(text).expect("preset");
    // Walk to a random node and change it.
    let mut paths: Vec<Vec<Value>> = Vec::new();
    collect_paths(&v, &mut Vec::new(), &mut paths);
    let path = paths[g.below(paths.len())].clone();
    let mut at = &mut v;
    for k in &path {
        at = match k {
            Value::String(s) => &mut at[s.as_str()],
            Value::Number(n) => &mut at[n.as_u64().unwrap_or(0) as usize],
            _ => unreachable!(),
        };
    }
    *at = match g.below(10) {
        0 => json!(-1.0),
        1 => json!(0),
        2 => json!(1e300),
        3 => json!("text"),
        4 => Value::Null,
        5 => json!([]),
        6 => json!([[1.0, 2.0], [3.0]]),
        7 => json!({"unknown": 1}),
        8 => match at.clone() {
            Value::Array(mut rows) => {
                rows.push(rows.first().cloned().unwrap_or(json!(0)));
                Value::Array(rows)
            }
            Value::Object(o) => Value::Array(o.into_iter().map(|(_, v)| v).collect()),
            other => json!([other]),
        },
        _ => json!(g.range(-1e3, 1e3)),
    };
    v.to_string()
}

fn collect_paths(v: &Value, at: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    out.push(at.clone());
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                at.push(json!(k));
                collect_paths(x, at, out);
                at.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(json!(i));
                collect_paths(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

/// What the campaign counts.
#[derive(Default, Debug)]
struct Tally {
    cases: usize,
    parsed: usize,
    checked: usize,
    synthesized: usize,
    feasible: usize,
    searched: usize,
    simulated: usize,
    input_errors: usize,
    solves: usize,
    findings: Vec<String>,
    /// The slowest cases (seconds, seed), for the campaign's report.
    slowest: Vec<(f64, u64)>,
}

fn job_output(job: &Job) -> Result<JobOutput, CoreError> {
    run(job, &CancelToken::new(), &mut |_| {})
}

/// A Monte-Carlo shared between `parts` workers as the browser's pool shares it.
fn pooled_simulation(job: &Job, parts: usize) -> Result<JobOutput, CoreError> {
    let cancel = CancelToken::new();
    let shares = (0..parts)
        .map(|k| simulation_share(job, k, parts, &cancel, &mut |_| {}))
        .collect::<Result<Vec<_>, _>>()?;
    assemble_simulation(job, shares, &cancel, &mut |_| {})
}

/// Errors must be the user's (named field or assumption), never the software's.
fn judge(
    t: &mut Tally,
    seed: u64,
    what: &str,
    r: Result<JobOutput, CoreError>,
) -> Option<JobOutput> {
    match r {
        Ok(out) => {
            if let Some(path) = first_non_finite(&out) {
                t.findings
                    .push(format!("seed {seed}: {what}: non-finite number at {path}"));
            }
            Some(out)
        }
        Err(e) => {
            match e.kind() {
                ErrorKind::Input => t.input_errors += 1,
                ErrorKind::Internal | ErrorKind::Cancelled => t
                    .findings
                    .push(format!("seed {seed}: {what}: internal error: {e}")),
            }
            None
        }
    }
}

/// One case through the whole pipeline. `searches` turns on the (costlier) bisections.
fn case(t: &mut Tally, seed: u64, searches: bool) {
    let before = t.findings.len();
    let text = run_case(t, seed, searches);
    // A finding carries its scenario, so it can be replayed without the generator.
    if t.findings.len() > before
        && let Some(f) = t.findings.last_mut()
    {
        f.push_str(&format!("\n    scenario: {text}"));
    }
}

fn run_case(t: &mut Tally, seed: u64, searches: bool) -> String {
    let mut g = Gen::new(seed);
    t.cases += 1;
    let text = if g.chance(0.35) {
        mutated(&mut g)
    } else {
        generated(&mut g).to_string()
    };
    // SPORADIC_FUZZ_PRINT=1: every case's scenario before it runs, to replay one with the CLI.
    if std::env::var_os("SPORADIC_FUZZ_PRINT").is_some() {
        println!("seed {seed}: {text}");
    }
    let scenario = match sporadic_core::parse_scenario(&text) {
        Ok(s) => s,
        Err(e) => {
            if e.kind() != ErrorKind::Input || e.field().is_none_or(str::is_empty) {
                t.findings
                    .push(format!("seed {seed}: parse: unnamed error {e}"));
            }
            t.input_errors += 1;
            return text;
        }
    };
    t.parsed += 1;
    let Some(JobOutput::Check(check)) = judge(
        t,
        seed,
        "check",
        job_output(&Job::Check {
            scenario: scenario.clone(),
        }),
    ) else {
        return text;
    };
    t.checked += 1;
    if check.design.is_none() {
        return text;
    }
    let synth = judge(
        t,
        seed,
        "synth",
        job_output(&Job::Synthesize {
            scenario: scenario.clone(),
            sampling_rate: None,
            decay_rate: None,
        }),
    );
    let Some(JobOutput::Synthesis(r)) = synth else {
        return text;
    };
    t.synthesized += 1;
    t.solves += 1;
    if r.feasible {
        t.feasible += 1;
        if !r.verified {
            t.findings.push(format!(
                "seed {seed}: synth: feasible at γ = {} but the exact rate is {:?}",
                r.decay_rate, r.ms_decay_rate
            ));
        }
    }
    if searches && g.chance(0.3) {
        search(t, seed, &scenario, &mut g);
    }
    // verify (given observer or the synthesized one) and simulate, on 1 and 2 threads.
    let mut with_observer = scenario.clone();
    if with_observer.observer.is_none()
        && let (Some(q), Some(w)) = (r.q.clone(), r.w.clone())
    {
        with_observer.observer = Some(sporadic_core::scenario::ObserverSpec { q, w });
    }
    if with_observer.observer.is_some() {
        let verified = judge(
            t,
            seed,
            "verify",
            job_output(&Job::Verify {
                scenario: with_observer.clone(),
            }),
        );
        // The process keys equal the Poisson ones under Poisson sampling.
        if let Some(JobOutput::Verify(v)) = &verified
            && matches!(
                v.process,
                sporadic_core::scenario::SamplingProcess::Poisson { .. }
            )
            && v.under_process.process_ms_decay_rate != Some(v.ms_decay_rate)
        {
            t.findings.push(format!(
                "seed {seed}: verify: process_ms_decay_rate {:?} ≠ ms_decay_rate {}",
                v.under_process.process_ms_decay_rate, v.ms_decay_rate
            ));
        }
        // optimize and robustness cost ~100× a case (up to ~15 s at their limits): 15 % of
        // the cases with searches in `cargo test`, fewer in a long campaign
        // (SPORADIC_FUZZ_BEYOND=0.02).
        let share = std::env::var("SPORADIC_FUZZ_BEYOND")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.15);
        if searches && g.chance(share) {
            beyond(t, seed, &with_observer, &mut g);
        }
        let sim = |threads| Job::Simulate {
            scenario: with_observer.clone(),
            overrides: SimulationOverrides {
                threads: Some(threads),
                displayed_paths: Some(1),
                ..Default::default()
            },
        };
        let one = judge(t, seed, "simulate", job_output(&sim(1)));
        if let Some(JobOutput::Simulation(a)) = one {
            t.simulated += 1;
            if let Ok(JobOutput::Simulation(b)) = job_output(&sim(2))
                && a != b
            {
                t.findings
                    .push(format!("seed {seed}: simulate: 1 and 2 threads differ"));
            }
            // The browser's pool: three shares of the batches assemble to the same answer.
            // Compared as JSON text, so that −0 and +0 differ too.
            let text = |o: &JobOutput| serde_json::to_string(o).unwrap_or_default();
            if g.chance(0.25)
                && pooled_simulation(&sim(1), 3).map(|o| text(&o))
                    != Ok(text(&JobOutput::Simulation(a)))
            {
                t.findings.push(format!(
                    "seed {seed}: simulate: a pool of 3 differs from one worker"
                ));
            }
        }
    }
    text
}

/// optimize and robustness: the optimizer is never worse than its start nor above the bound,
/// and its answer's rate recomputes to itself; robustness answers for every rate and process.
fn beyond(t: &mut Tally, seed: u64, scenario: &Scenario, g: &mut Gen) {
    let process = [
        None,
        Some(sporadic_core::scenario::ProcessKind::Periodic),
        Some(sporadic_core::scenario::ProcessKind::Erlang),
    ][g.below(3)];
    let shape = (process == Some(sporadic_core::scenario::ProcessKind::Erlang)).then_some(2.0);
    if let Some(JobOutput::Optimize(o)) = judge(
        t,
        seed,
        "optimize",
        job_output(&Job::Optimize {
            scenario: scenario.clone(),
            sampling_rate: None,
            process,
            shape,
            gain_bound: None,
        }),
    ) && let Some(r) = o.ms_decay_rate
    {
        if r < o.lmi_ms_decay_rate - 1e-9 * (1.0 + r.abs()) {
            t.findings.push(format!(
                "seed {seed}: optimize: {r} below its start {}",
                o.lmi_ms_decay_rate
            ));
        }
        if o.necessary_decay_rate
            .is_some_and(|b| r > b + 1e-8 * (1.0 + b.abs()))
        {
            t.findings.push(format!(
                "seed {seed}: optimize: {r} above the bound {:?}",
                o.necessary_decay_rate
            ));
        }
        if o.verified_ms_decay_rate
            .is_none_or(|v| (v - r).abs() > 1e-8 * (1.0 + r.abs()))
        {
            t.findings.push(format!(
                "seed {seed}: optimize: {r} recomputes to {:?}",
                o.verified_ms_decay_rate
            ));
        }
    }
    let points = 1 + g.below(4);
    if let Some(JobOutput::Robustness(r)) = judge(
        t,
        seed,
        "robustness",
        job_output(&Job::Robustness {
            scenario: scenario.clone(),
            rate_from: g.log_range(0.05, 5.0),
            rate_to: g.log_range(5.0, 100.0),
            points,
        }),
    ) && r.points.len() != 5 * points
    {
        t.findings.push(format!(
            "seed {seed}: robustness: {} points for {points} rates",
            r.points.len()
        ));
    }
}

/// min-rate and max-decay: their claims against each other and against synth.
fn search(t: &mut Tally, seed: u64, scenario: &Scenario, g: &mut Gen) {
    let gamma = g.log_range(0.01, 1.0);
    let Some(JobOutput::MinRate(r)) = judge(
        t,
        seed,
        "min-rate",
        job_output(&Job::MinRate {
            scenario: scenario.clone(),
            decay_rate: gamma,
        }),
    ) else {
        return;
    };
    t.searched += 1;
    t.solves += r.steps.iter().map(|s| 1 + s.retries).sum::<usize>();
    if r.steps.len() > 200 {
        t.findings
            .push(format!("seed {seed}: min-rate: {} steps", r.steps.len()));
    }
    if let Some(lam) = r.sampling_rate_min
        && r.stopped.is_none()
    {
        if lam < r.necessary_sampling_rate * (1.0 - 1e-12) {
            t.findings.push(format!(
                "seed {seed}: min-rate: λ_min {lam} below the necessary bound {}",
                r.necessary_sampling_rate
            ));
        }
        if let Some(s) = r
            .steps
            .iter()
            .find(|s| s.verdict == Verdict::Certified && s.sampling_rate < lam)
        {
            t.findings.push(format!(
                "seed {seed}: min-rate: certified probe {} below λ_min {lam}",
                s.sampling_rate
            ));
        }
        let below = job_output(&Job::Synthesize {
            scenario: scenario.clone(),
            sampling_rate: Some(0.99 * lam),
            decay_rate: Some(gamma),
        });
        t.solves += 1;
        if let Ok(JobOutput::Synthesis(b)) = below
            && b.feasible
        {
            t.findings.push(format!(
                "seed {seed}: synth certifies γ = {gamma} at 0.99·λ_min = {}",
                0.99 * lam
            ));
        }
    }
    if g.chance(0.3) {
        let m = judge(
            t,
            seed,
            "max-decay",
            job_output(&Job::MaxDecay {
                scenario: scenario.clone(),
                sampling_rate: None,
            }),
        );
        if let Some(JobOutput::MaxDecay(m)) = m {
            t.solves += m.steps.iter().map(|s| 1 + s.retries).sum::<usize>();
            if let Some(gm) = m.decay_rate_max
                && gm > m.necessary_decay_rate
            {
                t.findings.push(format!(
                    "seed {seed}: max-decay: γ_max {gm} above the bound {}",
                    m.necessary_decay_rate
                ));
            }
        }
    }
}

/// The cases seed, seed + 1, … on two threads (each case is independent and deterministic).
fn campaign(first_seed: u64, cases: usize, searches: bool) -> Tally {
    let half = cases / 2;
    let (a, b) = std::thread::scope(|scope| {
        let a = scope.spawn(|| campaign_range(first_seed, half, searches));
        let b = campaign_range(first_seed + half as u64, cases - half, searches);
        (a.join().unwrap_or_default(), b)
    });
    let mut t = a;
    t.cases += b.cases;
    t.parsed += b.parsed;
    t.checked += b.checked;
    t.synthesized += b.synthesized;
    t.feasible += b.feasible;
    t.searched += b.searched;
    t.simulated += b.simulated;
    t.input_errors += b.input_errors;
    t.solves += b.solves;
    t.findings.extend(b.findings);
    t.slowest.extend(b.slowest);
    t.slowest.sort_by(|a, b| b.0.total_cmp(&a.0));
    t.slowest.truncate(5);
    t
}

fn campaign_range(first_seed: u64, cases: usize, searches: bool) -> Tally {
    let mut t = Tally::default();
    for k in 0..cases as u64 {
        let seed = first_seed + k;
        let mut local = Tally::default();
        let start = std::time::Instant::now();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            case(&mut local, seed, searches);
            local
        }));
        t.slowest.push((start.elapsed().as_secs_f64(), seed));
        t.slowest.sort_by(|a, b| b.0.total_cmp(&a.0));
        t.slowest.truncate(5);
        match outcome {
            Ok(l) => {
                t.cases += l.cases;
                t.parsed += l.parsed;
                t.checked += l.checked;
                t.synthesized += l.synthesized;
                t.feasible += l.feasible;
                t.searched += l.searched;
                t.simulated += l.simulated;
                t.input_errors += l.input_errors;
                t.solves += l.solves;
                t.findings.extend(l.findings);
            }
            Err(_) => {
                t.cases += 1;
                t.findings.push(format!("seed {seed}: PANIC"));
            }
        }
    }
    t
}

#[test]
fn a_few_hundred_scenarios_keep_every_contract() {
    let t = campaign(1, 250, true);
    eprintln!("{t:?}");
    assert!(
        t.synthesized >= 50,
        "the generator reaches synthesis: {t:?}"
    );
    assert!(t.findings.is_empty(), "findings: {:#?}", t.findings);
}

/// Every seed a campaign once found something with, replayed on every run: the class stays
/// fixed. 2009777: `optimize` stepped to gains whose error flow overflowed, and the rate's
/// eigenvalues failed as an internal error (such a point now has no rate). 2076085: an
/// Erlang `optimize` of a 20-state observer ran 325 rate evaluations (2 minutes) on a budget
/// of 40; it is now refused by its cost before it runs
/// (`an_optimization_never_takes_more_evaluations_than_its_budget` tests the bound itself).
/// 2204059, 2207030, 2218496, 2220963, 2223236: once `synth` approached a failed λ from
/// above, it certified 0.99·λ_min where the search's last probe had not; the search now ends
/// with `synth`'s own computation there.
/// 2215330, 2215558, 2216960 (p = 1): an experiment that skipped that computation when
/// 0.99·λ_min lay under the single SDP's dual bound let `synth` certify there (10 of 2242
/// searches of seeds 2.2e6..): the dual bound is not a safe place to stop.
/// 1005805 (p = 1, entries of 10⁷): the search ran out of its 120 bisection probes before
/// its check 1 % below the answer, and `synth` certified there; such a search now reports
/// that it stopped.
const REGRESSION_SEEDS: &[u64] = &[
    2_009_777, 2_076_085, 2_204_059, 2_207_030, 2_218_496, 2_220_963, 2_223_236, 2_215_330,
    2_215_558, 2_216_960, 1_005_805,
];

#[test]
fn seeds_that_once_found_something_keep_every_contract() {
    for &seed in REGRESSION_SEEDS {
        let t = campaign(seed, 1, true);
        assert!(t.findings.is_empty(), "findings: {:#?}", t.findings);
    }
}

#[test]
#[ignore = "the long campaign: SPORADIC_FUZZ_CASES=100000, in release"]
fn fuzz_campaign() {
    let var = |k: &str, d: u64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let cases = var("SPORADIC_FUZZ_CASES", 10_000) as usize;
    let seed = var("SPORADIC_FUZZ_SEED", 1_000_000);
    let start = std::time::Instant::now();
    let t = campaign(seed, cases, true);
    println!(
        "fuzz campaign: {} cases from seed {seed} in {:.1} s: {} parsed, {} checked, {} reached synthesis ({} feasible), {} searches, {} simulated, {} input errors, {} LMI solves; {} findings",
        t.cases,
        start.elapsed().as_secs_f64(),
        t.parsed,
        t.checked,
        t.synthesized,
        t.feasible,
        t.searched,
        t.simulated,
        t.input_errors,
        t.solves,
        t.findings.len()
    );
    println!("  slowest cases (s, seed): {:?}", t.slowest);
    for f in &t.findings {
        println!("  {f}");
    }
    assert!(t.findings.is_empty());
}
