//! Timing reports for the same code natively and in wasm32 (node): Monte-Carlo path-steps per
//! second, and SDP solve times (the 8 × 8 Lyapunov LMI, Example 1's LMI 23). Ignored by
//! default and asserting nothing about speed (benchmarks, not timed tests); run in release:
//!
//!     cargo test --release -p sporadic-core --test throughput -- --ignored --nocapture
//!     cargo test --release -p sporadic-core --target wasm32-unknown-unknown --test throughput -- --include-ignored --nocapture

use sporadic_core::closed_loop::{FrontEnd, closed_loop};
use sporadic_core::engine::{EngineRequest, run_engine};
use sporadic_core::job::prepare;
use sporadic_core::sampling::SamplingProcess;
use sporadic_core::sampling::{EventLimits, draw_events};
use sporadic_core::scenario::Scenario;
use sporadic_core::{CancelToken, DecayRate, SamplingRate};

#[cfg(not(target_arch = "wasm32"))]
use std::time::Instant;
#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;
#[cfg(target_arch = "wasm32")]
use web_time::Instant;

const EXAMPLE1: &str = include_str!("../../../assets/presets/example1-published.json");

#[test]
#[ignore = "a throughput report, run on demand in release"]
fn monte_carlo_throughput_report() {
    let (_, model) = Scenario::from_json(EXAMPLE1).expect("preset");
    let design = prepare(&model).expect("design");
    let (q, w) = model.observer.clone().expect("observer");
    let cl = closed_loop(&design, Some((&q, &w)), &design.plant, FrontEnd::Observer).expect("loop");
    let s0 = cl.initial_state(
        &nalgebra::DVector::zeros(2),
        &nalgebra::DVector::from_vec(vec![0.0, 1.0]),
    );
    let paths = 1024;
    let unbounded = EventLimits {
        total: usize::MAX,
        per_step: usize::MAX,
        step: 0.01,
    };
    let events = draw_events(
        &SamplingProcess::Poisson { rate: 2.0 },
        20.0,
        0.0,
        1,
        paths,
        1,
        &unbounded,
    )
    .expect("no caps");
    let req = EngineRequest {
        closed_loop: &cl,
        initial_state: s0,
        horizon: 20.0,
        step: 0.01,
        steps: 2000,
        paths,
        events: &events,
        displayed: 0,
        squared_norms: vec![
            ("chi_tilde", cl.chi_tilde.clone().expect("χ̃")),
            ("x_alpha_tilde", cl.x_alpha_tilde.clone().expect("x̃_α")),
        ],
    };
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        run_engine(&req, 1, &CancelToken::new(), &mut |_| {}, "throughput").expect("runs");
        best = best.min(t.elapsed().as_secs_f64());
    }
    let msg = format!(
        "{} : {:.3e} path-steps/s single-threaded (best of 5, {:.1} ms)",
        if cfg!(target_arch = "wasm32") {
            "wasm32"
        } else {
            "native"
        },
        (paths * 2000) as f64 / best,
        best * 1e3
    );
    #[cfg(target_arch = "wasm32")]
    wasm_bindgen_test::console_log!("{msg}");
    #[cfg(not(target_arch = "wasm32"))]
    println!("{msg}");
}

#[test]
#[ignore = "a timing report, run on demand in release"]
fn sdp_solve_time_report() {
    use sporadic_core::lmi::{ObserverLmi, lyapunov_decay_certificate};
    let (_, model) =
        Scenario::from_json(include_str!("../../../assets/presets/example1.json")).expect("preset");
    let design = prepare(&model).expect("design");
    let lmi = ObserverLmi::new(&design);
    // The 8 × 8 Lyapunov LMI of the solver test: A upper triangular with decay 0.5.
    let a = nalgebra::DMatrix::from_fn(8, 8, |i, j| match (i, j) {
        _ if i == j => -0.5 - 0.3 * i as f64,
        _ if i < j => 0.3 * ((i + 2 * j) % 5) as f64 - 0.6,
        _ => 0.0,
    });
    let mut best = (f64::INFINITY, f64::INFINITY);
    for _ in 0..20 {
        let t = Instant::now();
        let c = lyapunov_decay_certificate(&a, 0.45, 1e-6).expect("solves");
        best.0 = best.0.min(t.elapsed().as_secs_f64());
        assert!(c.certified);
        let t = Instant::now();
        let s = lmi
            .solve(SamplingRate(2.0), DecayRate(0.1), model.margin)
            .expect("solves");
        best.1 = best.1.min(t.elapsed().as_secs_f64());
        assert!(s.certified);
    }
    let msg = format!(
        "{}: 8×8 Lyapunov LMI {:.2} ms, Example 1 LMI (23) {:.2} ms (best of 20, with the eigenvalue check)",
        if cfg!(target_arch = "wasm32") {
            "wasm32"
        } else {
            "native"
        },
        best.0 * 1e3,
        best.1 * 1e3
    );
    #[cfg(target_arch = "wasm32")]
    wasm_bindgen_test::console_log!("{msg}");
    #[cfg(not(target_arch = "wasm32"))]
    println!("{msg}");
}

/// Prints a timing line natively and under node.
fn report(msg: &str) {
    #[cfg(target_arch = "wasm32")]
    wasm_bindgen_test::console_log!("{msg}");
    #[cfg(not(target_arch = "wasm32"))]
    println!("{msg}");
}

/// Best of `n` runs of `f`, seconds.
fn best_of(n: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..n {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    best
}

#[test]
#[ignore = "a timing report, run on demand in release"]
fn beyond_the_paper_timing_report() {
    use sporadic_core::job::{Job, run};
    use sporadic_core::renewal::process_rates;
    use sporadic_core::synthesis::synthesize_observer;
    let json = include_str!("../../../assets/presets/example1.json");
    let (scenario, model) = Scenario::from_json(json).expect("preset");
    let design = prepare(&model).expect("design");
    let (_, observer) =
        synthesize_observer(&design, SamplingRate(2.0), DecayRate(0.1), model.margin).expect("lmi");
    let (q, w) = observer.expect("feasible at (2, 0.1)");
    let target = if cfg!(target_arch = "wasm32") {
        "wasm32"
    } else {
        "native"
    };
    for process in [
        SamplingProcess::Poisson { rate: 2.0 },
        SamplingProcess::Periodic { rate: 2.0 },
        SamplingProcess::Erlang {
            rate: 2.0,
            shape: 3,
        },
        SamplingProcess::Uniform { rate: 2.0 },
    ] {
        let t = best_of(5, || {
            process_rates(&design, &q, &w, &process).expect("rates");
        });
        report(&format!(
            "{target}: one exact rate evaluation, Example 1, {}: {:.3} ms (best of 5)",
            process.name(),
            t * 1e3
        ));
    }
    let cancel = CancelToken::new();
    let optimize = Job::Optimize {
        scenario: scenario.clone(),
        sampling_rate: None,
        process: None,
        shape: None,
        gain_bound: None,
    };
    let t = best_of(3, || {
        run(&optimize, &cancel, &mut |_| {}).expect("optimizes");
    });
    report(&format!(
        "{target}: one optimization, Example 1, Poisson λ = 2: {:.3} s (best of 3)",
        t
    ));
    let curve = Job::Curve {
        scenario,
        decay_from: 0.02,
        decay_to: 0.12,
        points: 25,
        threads: Some(1),
        optimized: true,
    };
    let t = best_of(1, || {
        run(&curve, &cancel, &mut |_| {}).expect("curve");
    });
    report(&format!(
        "{target}: 25-point λ(γ) curve with the exact-optimal λ, Example 1, 1 thread: {t:.2} s"
    ));
}
