//! The Monte-Carlo engine: exact against an independent integration, the jump map, the
//! statistics against the exact mean, thread independence, other processes, bad options.

#![allow(clippy::needless_range_loop)]

mod common;

use common::{EXAMPLE1, EXAMPLE1_PUBLISHED, EXAMPLE2, prepared, scenario, simulate};
use nalgebra::{DMatrix, DVector};
use sporadic_core::closed_loop::{FrontEnd, closed_loop};
use sporadic_core::engine::{EngineRequest, run_engine};
use sporadic_core::sampling::PathEvents;
use sporadic_core::scenario::{Baseline, ProcessKind, Scenario};
use sporadic_core::{CancelToken, CoreError, SimulationOverrides};

/// Classic RK4 with a fixed small step, landing exactly on each requested time.
fn rk4_to(f: &DMatrix<f64>, s: &mut DVector<f64>, from: f64, to: f64, dt: f64) {
    let mut t = from;
    while t < to {
        let h = dt.min(to - t);
        let k1 = f * &*s;
        let k2 = f * (&*s + &k1 * (h / 2.0));
        let k3 = f * (&*s + &k2 * (h / 2.0));
        let k4 = f * (&*s + &k3 * h);
        *s += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        t += h;
    }
}

#[test]
fn exact_simulation_matches_an_independent_rk4_integration_on_a_fixed_sampling_sequence() {
    let (model, design) = prepared(EXAMPLE1_PUBLISHED);
    let (q, w) = model.observer.clone().expect("published observer");
    let cl = closed_loop(&design, Some((&q, &w)), &design.plant, FrontEnd::Observer).expect("loop");
    let x0 = DVector::from_vec(vec![0.3, -0.2]);
    let w0 = DVector::from_vec(vec![0.0, 1.0]);
    let s0 = cl.initial_state(&x0, &w0);
    // Deterministic samples: inside steps, two in one step, and one exactly on a grid point.
    let times = [0.137, 0.5203, 0.5271, 1.0, 1.61803, 2.25, 2.7];
    let events = vec![PathEvents::at_times(times.to_vec())];
    let (h, steps) = (0.01, 300);
    let req = EngineRequest {
        closed_loop: &cl,
        initial_state: s0.clone(),
        horizon: 3.0,
        step: h,
        steps,
        paths: 1,
        events: &events,
        displayed: 1,
        squared_norms: vec![],
    };
    let out = run_engine(&req, 1, &CancelToken::new(), &mut |_| {}, "test").expect("runs");
    let shown = &out.displayed[0];
    // The reference: RK4 (dt = 1e-5) between samples, the jump map at each sample.
    let mut s = s0.clone();
    let mut t = 0.0;
    let mut next_event = 0;
    let scale = shown.e_p.iter().map(|e| e[0].abs()).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for k in 1..=steps {
        let grid = k as f64 * h;
        while next_event < times.len() && times[next_event] <= grid + 1e-15 {
            rk4_to(&cl.flow, &mut s, t, times[next_event], 1e-5);
            t = times[next_event];
            let jump = &shown.jumps[next_event];
            let before = DVector::from_vec(jump.before.clone());
            let state_scale = s.amax();
            assert!(
                (&before - &s).amax() <= 1e-9 * state_scale,
                "state before sample {next_event}"
            );
            s = &cl.jump * &s;
            next_event += 1;
        }
        rk4_to(&cl.flow, &mut s, t, grid, 1e-5);
        t = grid;
        let e = (&cl.error_output * &s)[0];
        worst = worst.max((e - shown.e_p[k][0]).abs());
    }
    eprintln!("max |e_p − RK4| = {worst:e} (scale {scale})");
    assert!(
        worst <= 1e-9 * scale,
        "max |e_p − RK4| = {worst:e} (scale {scale})"
    );
}

#[test]
fn the_jump_sets_chi2_to_the_sampled_error_minus_h2_chi1_and_nothing_else() {
    let (model, design) = prepared(EXAMPLE1_PUBLISHED);
    let (q, w) = model.observer.clone().expect("observer");
    let cl = closed_loop(&design, Some((&q, &w)), &design.plant, FrontEnd::Observer).expect("loop");
    let s = scenario(EXAMPLE1_PUBLISHED);
    let r = simulate(
        &s,
        &SimulationOverrides {
            paths: Some(2),
            horizon: Some(4.0),
            displayed_paths: Some(1),
            ..Default::default()
        },
    )
    .expect("runs");
    let shown = &r.observer.displayed[0];
    assert!(!shown.jumps.is_empty());
    let lay = &cl.layout;
    for j in &shown.jumps {
        let before = DVector::from_vec(j.before.clone());
        let e_p = (&cl.error_output * &before)[0];
        let chi1 = before.rows(lay.chi1.start, lay.chi1.len()).into_owned();
        let want = e_p - (&design.h2 * chi1)[0];
        let chi2_after = j.after[lay.chi2.start];
        assert!(
            (chi2_after - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "χ₂⁺ = {chi2_after}, e_p − H2 χ₁ = {want}"
        );
        for i in 0..lay.dim {
            if i != lay.chi2.start {
                assert_eq!(j.before[i], j.after[i], "component {i} must not jump");
            }
        }
    }
}

fn assert_mean_within_4_standard_errors(text: &str, paths: usize) {
    let s = scenario(text);
    let r = simulate(
        &s,
        &SimulationOverrides {
            paths: Some(paths),
            ..Default::default()
        },
    )
    .expect("runs");
    let exact = r
        .observer
        .exact_mean_e_p
        .as_ref()
        .expect("Poisson: exact mean");
    let stats = &r.observer.statistics;
    let p = exact[0].len();
    for t in [1.0, 5.0, 10.0, 20.0] {
        let k = (t / r.step).round() as usize;
        for i in 0..p {
            let (mc, se, ex) = (
                stats.mean_e_p[k][i],
                stats.stderr_e_p.as_ref().expect("many paths")[k][i],
                exact[k][i],
            );
            assert!(
                (mc - ex).abs() <= 4.0 * se + 1e-12,
                "t = {t}, e_p[{i}]: MC {mc} ± {se}, exact {ex}"
            );
        }
    }
    // The exact E‖χ̃‖² decays; so does the Monte-Carlo estimate (noisily).
    let exact_ms = r.ms_chi_tilde_exact.as_ref().expect("exact second moment");
    assert!(exact_ms.last().expect("grid") < &exact_ms[0]);
}

#[test]
fn example1_monte_carlo_mean_is_within_4_standard_errors_of_the_exact_mean() {
    assert_mean_within_4_standard_errors(EXAMPLE1, 400);
    assert_mean_within_4_standard_errors(EXAMPLE1_PUBLISHED, 400);
}

#[test]
fn example2_monte_carlo_mean_is_within_4_standard_errors_of_the_exact_mean() {
    assert_mean_within_4_standard_errors(EXAMPLE2, 300);
}

#[test]
fn results_are_bit_identical_whatever_the_number_of_threads() {
    let s = scenario(EXAMPLE1_PUBLISHED);
    let run = |threads| {
        let o = SimulationOverrides {
            paths: Some(70),
            horizon: Some(5.0),
            threads: Some(threads),
            baseline: Some(Baseline::Zoh),
            ..Default::default()
        };
        simulate(&s, &o).expect("runs")
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

/// A browser pool shares a Monte-Carlo's batches between workers: any partition (more parts
/// than batches included, shares arriving in any order) assembles to the whole run's answer,
/// bit for bit, baseline and displayed paths included. The whole run computes its statistics
/// as the engine goes, a chunk of grid times at a time (501 times here: a full chunk and a
/// partial one, the late half starting inside the first), the pool's from every path's e_p.
#[test]
fn a_monte_carlo_shared_by_any_pool_is_the_whole_run_bit_for_bit() {
    use sporadic_core::job::{Job, JobOutput, assemble_simulation, simulation_share};
    let job = Job::Simulate {
        scenario: scenario(EXAMPLE1_PUBLISHED),
        overrides: SimulationOverrides {
            paths: Some(100),
            horizon: Some(5.0),
            threads: Some(1),
            baseline: Some(Baseline::Zoh),
            displayed_paths: Some(4),
            ..Default::default()
        },
    };
    let cancel = CancelToken::new();
    let whole = sporadic_core::run(&job, &cancel, &mut |_| {}).expect("runs");
    for parts in [1usize, 2, 3, 7] {
        let mut shares: Vec<_> = (0..parts)
            .map(|part| simulation_share(&job, part, parts, &cancel, &mut |_| {}).expect("share"))
            .collect();
        shares.reverse();
        let assembled = assemble_simulation(&job, shares, &cancel, &mut |_| {}).expect("assembles");
        assert_eq!(assembled, whole, "a pool of {parts}");
    }
    let JobOutput::Simulation(r) = &whole else {
        panic!("a simulation")
    };
    assert_eq!(r.observer.displayed.len(), 4);
    assert!(r.baseline.is_some());
    // A share missing is an internal error, not a shorter answer.
    let partial = vec![simulation_share(&job, 0, 2, &cancel, &mut |_| {}).expect("share")];
    let e = assemble_simulation(&job, partial, &cancel, &mut |_| {}).expect_err("incomplete");
    assert_eq!(e.kind(), sporadic_core::ErrorKind::Internal, "{e}");
}

/// A pool shares only a Monte-Carlo large enough to repay it: Example 1's default (200 paths ×
/// 2 001 grid points) runs on one worker, 2 000 paths on up to 63 (its batches).
#[test]
fn only_a_large_monte_carlo_is_worth_sharing() {
    use sporadic_core::job::{Job, simulation_shares};
    let job = |paths| Job::Simulate {
        scenario: scenario(EXAMPLE1),
        overrides: SimulationOverrides {
            paths,
            ..Default::default()
        },
    };
    assert_eq!(simulation_shares(&job(None)), 1);
    assert_eq!(simulation_shares(&job(Some(2000))), 63);
    // Not a Monte-Carlo, or one that does not validate: one worker.
    assert_eq!(simulation_shares(&job(Some(0))), 1);
    let check = Job::Check {
        scenario: scenario(EXAMPLE1),
    };
    assert_eq!(simulation_shares(&check), 1);
}

#[test]
fn processes_outside_the_theory_have_no_exact_outputs_and_say_so() {
    let s = scenario(EXAMPLE1_PUBLISHED);
    for (kind, shape) in [
        (ProcessKind::Periodic, None),
        (ProcessKind::Uniform, None),
        (ProcessKind::Erlang, Some(3.0)),
        (ProcessKind::Pareto, Some(1.5)),
    ] {
        let o = SimulationOverrides {
            paths: Some(8),
            horizon: Some(2.0),
            process: Some(kind),
            shape,
            ..Default::default()
        };
        let r = simulate(&s, &o).expect("runs");
        assert!(r.outside_theory, "{kind:?}");
        assert!(r.observer.exact_mean_e_p.is_none() && r.ms_chi_tilde_exact.is_none());
        assert!(r.notes.iter().any(|n| n.contains("outside the theory")));
    }
    let periodic = SimulationOverrides {
        paths: Some(1),
        horizon: Some(2.0),
        process: Some(ProcessKind::Periodic),
        ..Default::default()
    };
    let r = simulate(&s, &periodic).expect("runs");
    assert_eq!(r.sample_times, vec![0.5, 1.0, 1.5, 2.0]);
}

#[test]
fn the_baseline_runs_on_the_very_same_sampling_sequences() {
    let s = scenario(EXAMPLE1_PUBLISHED);
    let o = SimulationOverrides {
        paths: Some(40),
        horizon: Some(10.0),
        baseline: Some(Baseline::Zoh),
        displayed_paths: Some(3),
        ..Default::default()
    };
    let r = simulate(&s, &o).expect("runs");
    let b = r.baseline.as_ref().expect("baseline");
    assert_eq!(b.front_end, "zero-order hold");
    for (x, y) in r.observer.displayed.iter().zip(&b.displayed) {
        assert_eq!(x.sample_times, y.sample_times);
    }
    assert!(
        b.exact_mean_e_p.is_some(),
        "the hold's mean is exact too under Poisson sampling"
    );
}

#[test]
fn measurement_noise_and_a_true_plant_are_accepted_and_reported() {
    let mut s = scenario(EXAMPLE1_PUBLISHED);
    let mut sim = s.simulation.clone().expect("preset has simulation");
    sim.measurement_noise = Some(0.01);
    let mut tp = s.plant.clone();
    tp.a[1][1] = 0.9; // a 12 % error on the unstable pole
    sim.true_plant = Some(tp);
    s.simulation = Some(sim);
    let r = simulate(
        &s,
        &SimulationOverrides {
            paths: Some(400),
            horizon: Some(4.0),
            ..Default::default()
        },
    )
    .expect("runs");
    assert!(r.model_mismatch && r.measurement_noise == 0.01);
    assert!(
        r.ms_chi_tilde_exact.is_none(),
        "the second moment of χ̃ is not exact any more"
    );
    // The mean stays exact (a linear ODE for any linear plant, and zero-mean noise does not
    // move it): the Monte-Carlo mean of the true plant lies within 4 standard errors of it.
    let exact = r
        .observer
        .exact_mean_e_p
        .as_ref()
        .expect("the mean stays exact");
    let stats = &r.observer.statistics;
    for t in [0.5, 1.0, 2.0, 4.0] {
        let k = (t / r.step).round() as usize;
        let (mc, se, ex) = (
            stats.mean_e_p[k][0],
            stats.stderr_e_p.as_ref().expect("many paths")[k][0],
            exact[k][0],
        );
        assert!(se > 0.0, "t = {t}: the paths differ");
        assert!(
            (mc - ex).abs() <= 4.0 * se,
            "t = {t}: MC {mc} ± {se}, exact {ex}"
        );
    }
}

fn sim_error(s: &Scenario, o: SimulationOverrides) -> CoreError {
    simulate(s, &o).expect_err("must be refused")
}

#[test]
fn bad_simulation_options_get_named_errors() {
    let s = scenario(EXAMPLE1_PUBLISHED);
    let field = |e: &CoreError| match e {
        CoreError::Invalid { field, .. } | CoreError::Shape { field, .. } => field.clone(),
        other => panic!("unexpected {other}"),
    };
    let e = sim_error(
        &s,
        SimulationOverrides {
            paths: Some(0),
            ..Default::default()
        },
    );
    assert_eq!(field(&e), "simulation.paths");
    let e = sim_error(
        &s,
        SimulationOverrides {
            horizon: Some(0.0),
            ..Default::default()
        },
    );
    assert_eq!(field(&e), "simulation.horizon");
    let e = sim_error(
        &s,
        SimulationOverrides {
            horizon: Some(-3.0),
            ..Default::default()
        },
    );
    assert_eq!(field(&e), "simulation.horizon");
    let e = sim_error(
        &s,
        SimulationOverrides {
            step: Some(0.0),
            ..Default::default()
        },
    );
    assert_eq!(field(&e), "simulation.step");
    let e = sim_error(
        &s,
        SimulationOverrides {
            horizon: Some(1.005),
            step: Some(0.01),
            ..Default::default()
        },
    );
    assert!(e.to_string().contains("not a whole number of steps"), "{e}");
    let e = sim_error(
        &s,
        SimulationOverrides {
            paths: Some(1_000_000),
            ..Default::default()
        },
    );
    assert!(e.to_string().contains("must be in 1..=100000"), "{e}");
    let e = sim_error(
        &s,
        SimulationOverrides {
            paths: Some(50_000),
            horizon: Some(1000.0),
            ..Default::default()
        },
    );
    assert!(e.to_string().contains("exceed the limit"), "{e}");
    let e = sim_error(
        &s,
        SimulationOverrides {
            step: Some(1e-7),
            ..Default::default()
        },
    );
    assert!(e.to_string().contains("steps; allowed"), "{e}");
    let e = sim_error(
        &s,
        SimulationOverrides {
            process: Some(ProcessKind::Erlang),
            shape: Some(2.5),
            ..Default::default()
        },
    );
    assert!(
        e.to_string()
            .starts_with("simulation.process.shape: erlang shape must be an integer"),
        "{e}"
    );
    let e = sim_error(
        &s,
        SimulationOverrides {
            process: Some(ProcessKind::Pareto),
            shape: Some(0.8),
            ..Default::default()
        },
    );
    assert!(
        e.to_string().contains("α must be a finite number > 1"),
        "{e}"
    );
    let e = sim_error(
        &s,
        SimulationOverrides {
            threads: Some(0),
            ..Default::default()
        },
    );
    assert_eq!(field(&e), "threads");

    let mut bad = s.clone();
    bad.simulation
        .as_mut()
        .expect("sim")
        .initial
        .as_mut()
        .expect("initial")
        .x_p = Some(vec![0.0, f64::NAN]);
    let e = sim_error(&bad, SimulationOverrides::default());
    assert_eq!(
        e.to_string(),
        "simulation.initial.x_p: entry 2 is NaN: entries must be finite"
    );
    let mut bad = s.clone();
    bad.simulation
        .as_mut()
        .expect("sim")
        .initial
        .as_mut()
        .expect("initial")
        .w = Some(vec![1.0, 2.0, 3.0]);
    let e = sim_error(&bad, SimulationOverrides::default());
    assert_eq!(
        e.to_string(),
        "simulation.initial.w: expected 2 entries (q), got 3"
    );
    let mut bad = s.clone();
    bad.simulation.as_mut().expect("sim").measurement_noise = Some(-1.0);
    assert_eq!(
        field(&sim_error(&bad, SimulationOverrides::default())),
        "simulation.measurement_noise"
    );
}

#[test]
fn a_cancelled_simulation_stops_with_cancelled() {
    let s = scenario(EXAMPLE1_PUBLISHED);
    let cancel = CancelToken::new();
    cancel.cancel();
    let e = common::simulate_cancellable(&s, &SimulationOverrides::default(), &cancel)
        .expect_err("cancelled");
    assert_eq!(e, CoreError::Cancelled);
}
