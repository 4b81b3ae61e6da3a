//! The soak run: every command at the documented limits (docs/scenario.md), timed, to show
//! that each answers in bounded time on this machine. A report, not a test of speed: it
//! asserts only that each job finishes with an answer or a named input error.
//!
//!     cargo test --release -p sporadic-core --test soak -- --ignored --nocapture

mod common;

use serde_json::{Value, json};
use sporadic_core::job::{Job, JobOutput, run};
use sporadic_core::{CancelToken, ErrorKind, SimulationOverrides, parse_scenario};

/// A deterministic plant of the given size (stable-ish, random entries).
fn plant(np: usize, m: usize, p: usize, q: usize, seed: u64) -> Value {
    let mut s = seed;
    let mut r = |scale: f64| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0) * scale
    };
    let mut mat = |rows: usize, cols: usize, scale: f64, diag: f64| -> Vec<Vec<f64>> {
        (0..rows)
            .map(|i| {
                (0..cols)
                    .map(|j| r(scale) + if i == j { diag } else { 0.0 })
                    .collect()
            })
            .collect()
    };
    json!({"A": mat(np, np, 0.6, -0.3), "B": mat(np, m, 1.0, 0.0), "E": mat(np, q, 1.0, 0.0),
           "C": mat(p, np, 1.0, 0.0), "F": mat(p, q, 1.0, 0.0)})
}

/// n = 24 with p = 4 (n_p = 8, constant references), and n = 24 with q = 6 (three harmonics).
fn at_limits() -> Vec<(&'static str, Value)> {
    let mut s6 = vec![vec![0.0; 6]; 6];
    for (k, w) in [0.5, 1.3, 2.1].into_iter().enumerate() {
        s6[2 * k][2 * k + 1] = w;
        s6[2 * k + 1][2 * k] = -w;
    }
    let base = |plant: Value, s: Value, np: usize, q: usize| {
        json!({"plant": plant, "exosystem": {"S": s}, "sampling": {"rate": 20.0},
               "synthesis": {"decay_rate": 0.05},
               "design": {"control_decay": 0.3, "estimation_decay": 0.5},
               "simulation": {"horizon": 20, "step": 0.01, "paths": 200,
                              "initial": {"x_p": vec![1.0; np], "w": vec![1.0; q]}}})
    };
    vec![
        (
            "n = 24, p = 4",
            base(plant(8, 4, 4, 1, 3), json!([[0.0]]), 8, 1),
        ),
        ("n = 24, q = 6", base(plant(6, 1, 1, 6, 5), json!(s6), 6, 6)),
    ]
}

fn timed(what: &str, job: &Job) -> Option<JobOutput> {
    let start = std::time::Instant::now();
    let r = run(job, &CancelToken::new(), &mut |_| {});
    let t = start.elapsed().as_secs_f64();
    match r {
        Ok(out) => {
            println!("{t:7.2} s  {what}: answered");
            Some(out)
        }
        Err(e) => {
            assert_eq!(e.kind(), ErrorKind::Input, "{what}: {e}");
            println!("{t:7.2} s  {what}: refused: {e}");
            None
        }
    }
}

#[test]
#[ignore = "the soak run at the documented limits, in release"]
fn every_command_at_the_documented_limits() {
    for (name, v) in at_limits() {
        let s = parse_scenario(&v.to_string()).expect("valid");
        timed(
            &format!("{name}: check"),
            &Job::Check {
                scenario: s.clone(),
            },
        );
        let synth = timed(
            &format!("{name}: synth"),
            &Job::Synthesize {
                scenario: s.clone(),
                sampling_rate: None,
                decay_rate: None,
            },
        );
        timed(
            &format!("{name}: min-rate"),
            &Job::MinRate {
                scenario: s.clone(),
                decay_rate: 0.05,
            },
        );
        timed(
            &format!("{name}: max-decay"),
            &Job::MaxDecay {
                scenario: s.clone(),
                sampling_rate: None,
            },
        );
        // 400 points are refused for these sizes; then the most the limit allows, on every
        // core and on one (the limit is meant to hold on one).
        let curve = |points: usize, threads: Option<usize>| Job::Curve {
            scenario: s.clone(),
            decay_from: 0.01,
            decay_to: 0.3,
            points,
            threads,
            optimized: false,
        };
        let most = match run(&curve(400, None), &CancelToken::new(), &mut |_| {}) {
            Err(e) => {
                println!("   0.00 s  {name}: curve of 400 points: refused: {e}");
                e.to_string()
                    .split("at most ")
                    .nth(1)
                    .and_then(|t| t.split(' ').next())
                    .and_then(|n| n.parse::<usize>().ok())
                    .unwrap_or(1)
            }
            Ok(_) => 400,
        };
        for threads in [None, Some(1)] {
            timed(
                &format!(
                    "{name}: curve of {most} points (the limit), {}",
                    threads.map_or("every core".to_string(), |t| format!("{t} thread"))
                ),
                &curve(most, threads),
            );
        }
        // The commands beyond the paper at the same sizes: each priced before it runs.
        use sporadic_core::scenario::ProcessKind;
        for (process, shape, label) in [
            (None, None, "poisson"),
            (Some(ProcessKind::Periodic), None, "periodic"),
            (Some(ProcessKind::Erlang), Some(2.0), "erlang k = 2"),
        ] {
            timed(
                &format!("{name}: optimize ({label})"),
                &Job::Optimize {
                    scenario: s.clone(),
                    sampling_rate: None,
                    process,
                    shape,
                    gain_bound: None,
                },
            );
        }
        timed(
            &format!("{name}: robustness, 200 rates × 5 processes"),
            &Job::Robustness {
                scenario: s.clone(),
                rate_from: 0.1,
                rate_to: 100.0,
                points: 200,
            },
        );
        let Some(JobOutput::Synthesis(r)) = synth else {
            continue;
        };
        let (Some(q), Some(w)) = (r.q.clone(), r.w.clone()) else {
            continue;
        };
        let mut given = s.clone();
        given.observer = Some(sporadic_core::scenario::ObserverSpec { q, w });
        let mut long = given.clone();
        if let Some(sim) = long.simulation.as_mut() {
            sim.horizon = 2000.0; // 200 000 steps: the grid limit
        }
        timed(
            &format!("{name}: verify on 200 000 grid points"),
            &Job::Verify { scenario: long },
        );
        for (paths, horizon, baseline, shown) in [
            (2400, 20.0, false, 16),
            (1200, 20.0, true, 16),
            (20, 2000.0, false, 1),
        ] {
            timed(
                &format!(
                    "{name}: simulate {paths} paths × {} steps{}",
                    (horizon / 0.01) as usize,
                    if baseline { " + zoh" } else { "" }
                ),
                &Job::Simulate {
                    scenario: given.clone(),
                    overrides: SimulationOverrides {
                        paths: Some(paths),
                        horizon: Some(horizon),
                        baseline: baseline.then_some(sporadic_core::scenario::Baseline::Zoh),
                        displayed_paths: Some(shown),
                        ..Default::default()
                    },
                },
            );
        }
    }
    // Example 1 at the sample and path limits.
    let e1 = common::scenario(common::EXAMPLE1_PUBLISHED);
    for (what, o) in [
        (
            "Example 1: simulate 9 995 paths × 2 000 steps + zoh",
            SimulationOverrides {
                paths: Some(9995),
                baseline: Some(sporadic_core::scenario::Baseline::Zoh),
                ..Default::default()
            },
        ),
        (
            "Example 1: simulate 100 000 paths × 199 steps",
            SimulationOverrides {
                paths: Some(100_000),
                horizon: Some(1.99),
                ..Default::default()
            },
        ),
        (
            "Example 1: Pareto α = 1.000001",
            SimulationOverrides {
                process: Some(sporadic_core::scenario::ProcessKind::Pareto),
                shape: Some(1.000001),
                ..Default::default()
            },
        ),
        (
            "Example 1: Pareto α = 1.05, 2 000 paths",
            SimulationOverrides {
                paths: Some(2000),
                process: Some(sporadic_core::scenario::ProcessKind::Pareto),
                shape: Some(1.05),
                ..Default::default()
            },
        ),
    ] {
        timed(
            what,
            &Job::Simulate {
                scenario: e1.clone(),
                overrides: o,
            },
        );
    }
    timed(
        "Example 1: curve of 400 points",
        &Job::Curve {
            scenario: common::scenario(common::EXAMPLE1),
            decay_from: 0.01,
            decay_to: 0.3,
            points: 400,
            threads: None,
            optimized: false,
        },
    );
}
