//! The best observer of the structure (docs/math.md §12): the exact gradient against finite
//! differences, the optimizer never worse than its start, at least as good as a multi-start
//! derivative-free search, every returned design's rate recomputed independently, and what it
//! gains where the LMI has nothing to say (periodic sampling).

mod common;

use common::{EXAMPLE1, EXAMPLE2, RAMP, TWO_OUTPUT_PRESET, prepared};
use nalgebra::DMatrix;
use sporadic_core::CancelToken;
use sporadic_core::design::Design;
use sporadic_core::moments::exact_rates;
use sporadic_core::optimize::{OptimizeSettings, optimize_observer, poisson_rate_gradient};
use sporadic_core::renewal::process_rates;
use sporadic_core::scenario::SamplingProcess;
use sporadic_core::synthesis::synthesize_observer;
use sporadic_core::{DecayRate, SamplingRate};

fn lmi_design(text: &str) -> (Design, DMatrix<f64>, DMatrix<f64>, f64) {
    let (m, d) = prepared(text);
    let (_, obs) = synthesize_observer(
        &d,
        m.sampling_rate,
        m.decay_rate.unwrap_or(DecayRate(0.1)),
        m.margin,
    )
    .expect("solves");
    let (q, w) = obs.expect("feasible");
    (d, q, w, m.sampling_rate.get())
}

fn rate_of(d: &Design, q: &DMatrix<f64>, w: &DMatrix<f64>, lambda: f64) -> f64 {
    exact_rates(d, q, w, SamplingRate(lambda))
        .expect("rates")
        .ms_decay_rate
}

#[test]
fn the_exact_gradient_of_the_rate_matches_finite_differences() {
    for text in [EXAMPLE1, TWO_OUTPUT_PRESET] {
        let (d, q, w, lambda) = lmi_design(text);
        let (r, gq, gw) = poisson_rate_gradient(&d, &q, &w, lambda)
            .expect("computes")
            .expect("a simple top eigenvalue");
        assert!((r - rate_of(&d, &q, &w, lambda)).abs() < 1e-12);
        let mut worst: f64 = 0.0;
        for (which, g) in [("Q", &gq), ("W", &gw)] {
            for i in 0..g.nrows() {
                for j in 0..g.ncols() {
                    let (mut qp, mut wp) = (q.clone(), w.clone());
                    let (mut qm, mut wm) = (q.clone(), w.clone());
                    let base = if which == "Q" { q[(i, j)] } else { w[(i, j)] };
                    let h = 1e-5 * (1.0 + base.abs());
                    if which == "Q" {
                        qp[(i, j)] += h;
                        qm[(i, j)] -= h;
                    } else {
                        wp[(i, j)] += h;
                        wm[(i, j)] -= h;
                    }
                    let fd =
                        (rate_of(&d, &qp, &wp, lambda) - rate_of(&d, &qm, &wm, lambda)) / (2.0 * h);
                    let scale = g.amax().max(1e-8);
                    worst = worst.max((fd - g[(i, j)]).abs() / scale);
                }
            }
        }
        eprintln!("gradient vs central differences: worst relative error {worst:.1e}");
        assert!(worst < 1e-4, "{worst}");
    }
}

/// Nelder–Mead on −r from several starts (the derivative-free reference).
fn nelder_mead_best(
    d: &Design,
    q: &DMatrix<f64>,
    w: &DMatrix<f64>,
    lambda: f64,
    starts: usize,
) -> f64 {
    let (n, p) = (q.nrows(), q.ncols());
    let x0: Vec<f64> = q.iter().chain(w.iter()).copied().collect();
    let f = |x: &[f64]| -> f64 {
        let qq = DMatrix::from_column_slice(n, p, &x[..n * p]);
        let ww = DMatrix::from_column_slice(p, p, &x[n * p..]);
        let r = rate_of(d, &qq, &ww, lambda);
        if r.is_finite() { -r } else { f64::INFINITY }
    };
    let dim = x0.len();
    let mut best = f(&x0);
    let mut seed = 12345u64;
    for s in 0..starts {
        let mut simplex: Vec<Vec<f64>> = vec![x0.clone()];
        for i in 0..dim {
            let mut v = x0.clone();
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let jitter = 0.05 + 0.1 * (seed >> 40) as f64 / (1u64 << 24) as f64;
            v[i] += jitter * (1.0 + v[i].abs()) * if (s + i) % 2 == 0 { 1.0 } else { -1.0 };
            simplex.push(v);
        }
        let mut values: Vec<f64> = simplex.iter().map(|v| f(v)).collect();
        for _ in 0..250 * dim {
            let mut idx: Vec<usize> = (0..=dim).collect();
            idx.sort_by(|a, b| values[*a].total_cmp(&values[*b]));
            let (bi, wi, si) = (idx[0], idx[dim], idx[dim - 1]);
            let centroid: Vec<f64> = (0..dim)
                .map(|k| idx[..dim].iter().map(|&i| simplex[i][k]).sum::<f64>() / dim as f64)
                .collect();
            let point = |t: f64| -> Vec<f64> {
                (0..dim)
                    .map(|k| centroid[k] + t * (simplex[wi][k] - centroid[k]))
                    .collect()
            };
            let xr = point(-1.0);
            let fr = f(&xr);
            if fr < values[bi] {
                let xe = point(-2.0);
                let fe = f(&xe);
                if fe < fr {
                    simplex[wi] = xe;
                    values[wi] = fe;
                } else {
                    simplex[wi] = xr;
                    values[wi] = fr;
                }
            } else if fr < values[si] {
                simplex[wi] = xr;
                values[wi] = fr;
            } else {
                let xc = point(0.5);
                let fc = f(&xc);
                if fc < values[wi] {
                    simplex[wi] = xc;
                    values[wi] = fc;
                } else {
                    let b = simplex[bi].clone();
                    for i in 0..=dim {
                        if i != bi {
                            simplex[i] = (0..dim)
                                .map(|k| b[k] + 0.5 * (simplex[i][k] - b[k]))
                                .collect();
                            values[i] = f(&simplex[i]);
                        }
                    }
                }
            }
        }
        best = best.min(values.iter().copied().fold(f64::INFINITY, f64::min));
    }
    -best
}

#[test]
fn the_optimizer_is_never_worse_than_its_start_and_at_least_as_good_as_nelder_mead() {
    for (name, text) in [("example1", EXAMPLE1), ("ramp", RAMP)] {
        let (d, q, w, lambda) = lmi_design(text);
        let settings = OptimizeSettings {
            process: SamplingProcess::Poisson { rate: lambda },
            gain_bound: None,
            restarts: 3,
            max_evaluations: 4000,
            seed: 7,
        };
        let out = optimize_observer(&d, &q, &w, &settings, &CancelToken::new(), &mut |_| {})
            .expect("optimizes");
        let start = rate_of(&d, &q, &w, lambda);
        let got = out.rate.expect("a rate");
        // Recomputed independently of the optimizer, from the returned matrices.
        let again = rate_of(&d, &out.q, &out.w, lambda);
        assert!(
            (again - got).abs() < 1e-10 * (1.0 + got.abs()),
            "{name}: {got} vs {again}"
        );
        assert!(got >= start - 1e-12, "{name}: {got} < start {start}");
        let nm = nelder_mead_best(&d, &q, &w, lambda, 2);
        let ceiling = d.best_possible_ms_decay_rate(SamplingRate(lambda));
        eprintln!(
            "{name}: LMI design {start:.4}, optimized {got:.4} ({} evaluations, stationarity {:.1e}), Nelder–Mead {nm:.4}, ceiling λ − 2 sa(𝔄) = {ceiling:.4}",
            out.evaluations, out.stationarity
        );
        assert!(
            got >= nm - 1e-3 * nm.abs().max(0.1),
            "{name}: {got} below Nelder–Mead {nm}"
        );
        assert!(got <= ceiling + 1e-9, "{name}: above the ceiling");
    }
}

#[test]
fn under_periodic_sampling_the_optimizer_gains_where_the_lmi_has_nothing_to_say() {
    let (d, q, w, lambda) = lmi_design(EXAMPLE2);
    let process = SamplingProcess::Periodic { rate: lambda };
    let start = process_rates(&d, &q, &w, &process).expect("rates");
    let settings = OptimizeSettings {
        process,
        gain_bound: None,
        restarts: 1,
        max_evaluations: 1500,
        seed: 3,
    };
    let out = optimize_observer(&d, &q, &w, &settings, &CancelToken::new(), &mut |_| {})
        .expect("optimizes");
    let again = process_rates(&d, &out.q, &out.w, &process).expect("rates");
    eprintln!(
        "example2, periodic at λ = {lambda}: LMI design {:?}, optimized {:?} (deadbeat: {}), {} evaluations",
        start.ms_decay_rate, out.rate, out.deadbeat, out.evaluations
    );
    let before = start.ms_decay_rate.unwrap_or(f64::NEG_INFINITY);
    match (out.rate, again.ms_decay_rate) {
        (Some(r), Some(a)) => {
            assert!((r - a).abs() < 1e-8 * (1.0 + r.abs()));
            assert!(r >= before, "{r} < {before}");
        }
        (None, _) => assert!(out.deadbeat && again.deadbeat, "deadbeat reported as such"),
        other => panic!("{other:?}"),
    }
    assert!(
        (out.q.iter().chain(out.w.iter()))
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
            <= out.gain_bound * (1.0 + 1e-12)
    );
}

/// The budget is a bound, not a wish: a gradient by differences (2 dim θ + 1 rate evaluations)
/// is asked for only when the budget affords all of it, so no process, start or restart takes
/// more evaluations than the budget and the start's one. (The fuzz campaign found an Erlang
/// optimization of the `two-output` design that ran 325 evaluations, 2 minutes, on a budget
/// of 40.)
#[test]
fn an_optimization_never_takes_more_evaluations_than_its_budget() {
    let (d, q, w, lambda) = lmi_design(EXAMPLE2);
    let per_gradient = 2 * (q.len() + w.len()) + 1;
    for process in [
        SamplingProcess::Periodic { rate: lambda },
        SamplingProcess::Erlang {
            rate: lambda,
            shape: 2,
        },
        SamplingProcess::Poisson { rate: lambda },
    ] {
        // Less than one gradient, a few gradients, and a budget cut mid-gradient.
        for budget in [
            per_gradient - 1,
            3 * per_gradient,
            3 * per_gradient + per_gradient / 2,
        ] {
            let settings = OptimizeSettings {
                process,
                gain_bound: None,
                restarts: 2,
                max_evaluations: budget,
                seed: 5,
            };
            let out = optimize_observer(&d, &q, &w, &settings, &CancelToken::new(), &mut |_| {})
                .expect("optimizes");
            assert!(
                out.evaluations <= budget + 1,
                "{process:?}: {} evaluations on a budget of {budget}",
                out.evaluations
            );
        }
    }
}

/// What an optimization costs is checked before it runs: an Erlang optimization of the
/// 20-state `two-output` observer (81 rate evaluations of ~7e8 operations per gradient) is
/// refused, naming the field, instead of running for minutes.
#[test]
fn an_optimization_whose_gradients_do_not_fit_the_limit_is_refused_naming_the_process() {
    let scenario: sporadic_core::Scenario =
        sporadic_core::parse_scenario(TWO_OUTPUT_PRESET).expect("preset");
    let job = sporadic_core::Job::Optimize {
        scenario,
        sampling_rate: None,
        process: Some(sporadic_core::scenario::ProcessKind::Erlang),
        shape: Some(2.0),
        gain_bound: None,
    };
    let e = sporadic_core::run(&job, &CancelToken::new(), &mut |_| {}).expect_err("refused");
    assert_eq!(e.kind(), sporadic_core::ErrorKind::Input, "{e}");
    assert_eq!(e.field(), Some("simulation.process"), "{e}");
    assert!(e.to_string().contains("gradients"), "{e}");
}
