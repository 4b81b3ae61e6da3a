//! Exact analysis beyond Poisson (docs/math.md §7b, §11): each closed form against an
//! independent computation, the root search against the finite generators, the rates against
//! Monte-Carlo slopes where the fourth moment is finite, and the noise floor against the
//! Monte-Carlo.

mod common;

use common::{
    EXAMPLE1, EXAMPLE1_PUBLISHED, EXAMPLE2, EXAMPLE2_PUBLISHED, RAMP, TWO_OUTPUT_PRESET, prepared,
    scenario, simulate,
};
use nalgebra::DMatrix;
use sporadic_core::SimulationOverrides;
use sporadic_core::design::Design;
use sporadic_core::linalg::{expm, spectral_abscissa};
use sporadic_core::moments::{error_flow, exact_rates, jump_reset};
use sporadic_core::renewal::{
    erlang_rates, interval_expectation, process_rates, renewal_ms_rate_by_root,
};
use sporadic_core::scenario::{ProcessKind, SamplingProcess};
use sporadic_core::synthesis::synthesize_observer as synthesize;
use sporadic_core::{DecayRate, SamplingRate};

/// (preset, design, Q, W, λ)
type PresetDesign = (&'static str, Design, DMatrix<f64>, DMatrix<f64>, f64);

/// A design of each preset: its given observer, or one synthesized at its (λ, γ).
fn designs() -> Vec<PresetDesign> {
    let mut out = Vec::new();
    for (name, text) in [
        ("example1", EXAMPLE1),
        ("example1-published", EXAMPLE1_PUBLISHED),
        ("example2", EXAMPLE2),
        // The printed design: not mean-square stable (rate −2.81), the roots agree all the same.
        ("example2-published", EXAMPLE2_PUBLISHED),
        ("ramp-double-integrator", RAMP),
        ("two-output", TWO_OUTPUT_PRESET),
    ] {
        let (m, d) = prepared(text);
        let rate = m.sampling_rate;
        let (q, w) = match &m.observer {
            Some((q, w)) => (q.clone(), w.clone()),
            None => {
                let gamma = m.decay_rate.unwrap_or(DecayRate(0.1));
                let (_, obs) = synthesize(&d, rate, gamma, m.margin).expect("solves");
                obs.expect("feasible at the preset's (λ, γ)")
            }
        };
        out.push((name, d, q, w, rate.get()));
    }
    out
}

#[test]
fn poisson_root_of_rho_k_r_equals_the_generator_rate_on_every_preset() {
    for (name, d, q, w, rate) in designs() {
        let m = error_flow(&d, &q, &w);
        let n = jump_reset(d.n, d.dims.outputs);
        let generator = exact_rates(&d, &q, &w, SamplingRate(rate))
            .expect("rates")
            .ms_decay_rate;
        let (root, tail) = renewal_ms_rate_by_root(&SamplingProcess::Poisson { rate }, &m, &n)
            .expect("computes")
            .expect("a root");
        let rel = (root - generator).abs() / generator.abs().max(1e-12);
        eprintln!(
            "{name}: −sa(𝓛) = {generator:.12}, root of ρ(K_r) = 1: {root:.12} (tail-limited: {tail}), rel {rel:.1e}"
        );
        // Measured: 5e-13 to 2e-11 on five presets, 3.6e-10 on Example 2, whose dominant
        // eigenvalue is the most sensitive (both routes compute an eigenvalue of a non-normal
        // operator; a two-sided Rayleigh quotient puts the generator's within 6e-11).
        assert!(rel < 1e-9, "{name}: {generator} vs {root}");
    }
}

#[test]
fn erlang_root_search_equals_the_block_generator_and_periodic_its_closed_form() {
    for (name, d, q, w, rate) in designs() {
        let m = error_flow(&d, &q, &w);
        let n = jump_reset(d.n, d.dims.outputs);
        for k in [2, 3] {
            let process = SamplingProcess::Erlang { rate, shape: k };
            let (ms, _mean) = erlang_rates(&m, &n, rate, k)
                .expect("rates")
                .expect("small");
            let (root, _) = renewal_ms_rate_by_root(&process, &m, &n)
                .expect("computes")
                .expect("root");
            assert!(
                (ms - root).abs() <= 1e-8 * (1.0 + ms.abs()),
                "{name} erlang k = {k}: −sa(𝓛_k) = {ms}, root {root}"
            );
        }
        // Periodic: −2λ ln ρ(N e^{M/λ}) against the root search on K_r = e^{r/λ} B e^{A/λ}.
        let process = SamplingProcess::Periodic { rate };
        let closed = process_rates(&d, &q, &w, &process).expect("rates");
        let (root, _) = renewal_ms_rate_by_root(&process, &m, &n)
            .expect("computes")
            .expect("root");
        let ms = closed.ms_decay_rate.expect("not deadbeat");
        assert!(
            (ms - root).abs() <= 1e-8 * (1.0 + ms.abs()),
            "{name} periodic: {ms} vs {root}"
        );
    }
}

/// Composite Gauss–Legendre (8 points per panel) of f over [a, b].
fn quadrature(a: f64, b: f64, panels: usize, f: impl Fn(f64) -> DMatrix<f64>) -> DMatrix<f64> {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let h = (b - a) / panels as f64;
    let mut sum: Option<DMatrix<f64>> = None;
    for k in 0..panels {
        let mid = a + (k as f64 + 0.5) * h;
        for (x, w) in X.iter().zip(W) {
            for s in [-1.0, 1.0] {
                let v = f(mid + s * x * h / 2.0) * (w * h / 2.0);
                sum = Some(match sum {
                    Some(acc) => acc + v,
                    None => v,
                });
            }
        }
    }
    sum.expect("panels")
}

#[test]
fn closed_forms_of_e_exp_c_tau_match_a_quadrature_of_the_expectation() {
    // A non-normal C with a stable part, a slow mode and an oscillation.
    let c = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, 0.0, 0.2, 1.5, 0.0, -1.5, 0.2]);
    let rate = 2.0;
    let law_density = |kind: &str, t: f64| -> f64 {
        match kind {
            "uniform" => {
                if t <= 2.0 / rate {
                    rate / 2.0
                } else {
                    0.0
                }
            }
            "erlang3" => {
                let kl = 3.0 * rate;
                kl.powi(3) * t * t * (-kl * t).exp() / 2.0
            }
            "poisson" => rate * (-rate * t).exp(),
            _ => unreachable!(),
        }
    };
    for (kind, process, upper) in [
        ("uniform", SamplingProcess::Uniform { rate }, 2.0 / rate),
        ("erlang3", SamplingProcess::Erlang { rate, shape: 3 }, 40.0),
        ("poisson", SamplingProcess::Poisson { rate }, 60.0),
    ] {
        let closed = interval_expectation(&process, &c)
            .expect("ok")
            .expect("finite");
        let numeric = quadrature(0.0, upper, 400, |t| {
            expm(&(&c * t)).expect("expm") * law_density(kind, t)
        });
        let err = (&closed - &numeric).amax() / closed.amax();
        eprintln!("{kind}: closed form vs quadrature, relative {err:.1e}");
        assert!(err < 1e-9, "{kind}: {err}");
    }
    // Periodic is the exponential itself; Poisson diverges once sa(C) ≥ λ.
    let periodic = interval_expectation(&SamplingProcess::Periodic { rate }, &c).expect("ok");
    assert!((periodic.expect("finite") - expm(&(&c / rate)).expect("expm")).amax() < 1e-14);
    let fast = &c + DMatrix::<f64>::identity(3, 3) * 2.0;
    assert!(spectral_abscissa(&fast).expect("sa") >= rate);
    assert!(
        interval_expectation(&SamplingProcess::Poisson { rate }, &fast)
            .expect("ok")
            .is_none()
    );
}

fn slope_of_log(time: &[f64], values: &[f64], from: f64, to: f64) -> f64 {
    let pts: Vec<(f64, f64)> = time
        .iter()
        .zip(values)
        .filter(|(t, v)| **t >= from && **t <= to && **v > 0.0)
        .map(|(t, v)| (*t, v.ln()))
        .collect();
    let n = pts.len() as f64;
    let (st, sv) = pts.iter().fold((0.0, 0.0), |(a, b), (t, v)| (a + t, b + v));
    let (mt, mv) = (st / n, sv / n);
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), (t, v)| {
        (a + (t - mt) * (v - mv), b + (t - mt) * (t - mt))
    });
    num / den
}

#[test]
fn periodic_and_uniform_rates_match_monte_carlo_slopes_where_the_fourth_moment_is_finite() {
    // Bounded intervals: every moment stays finite (7b.10), so the Monte-Carlo slope of
    // log E‖χ̃‖² is a sound check of r⋆. Example 1 at λ = 4.
    let mut s = scenario(EXAMPLE1);
    s.sampling.rate = 4.0;
    let (m, d) = {
        let text = serde_json::to_string(&s).expect("json");
        prepared(&text)
    };
    let (_, obs) = synthesize(&d, m.sampling_rate, DecayRate(0.1), m.margin).expect("solves");
    let (q, w) = obs.expect("feasible");
    s.observer = Some(sporadic_core::scenario::ObserverSpec {
        q: q.row_iter().map(|r| r.iter().copied().collect()).collect(),
        w: w.row_iter().map(|r| r.iter().copied().collect()).collect(),
    });
    for (kind, paths) in [(ProcessKind::Periodic, 1), (ProcessKind::Uniform, 4000)] {
        let process = SamplingProcess::from_spec(
            &sporadic_core::scenario::ProcessSpec { kind, shape: None },
            4.0,
        )
        .expect("process");
        let exact = process_rates(&d, &q, &w, &process).expect("rates");
        let r = exact.ms_decay_rate.expect("a rate");
        let report = simulate(
            &s,
            &SimulationOverrides {
                paths: Some(paths),
                horizon: Some(16.0),
                process: Some(kind),
                ..Default::default()
            },
        )
        .expect("simulates");
        let mc = report.ms_chi_tilde_mc.as_ref().expect("MC moment");
        let slope = -slope_of_log(&report.time, mc, 6.0, 16.0);
        eprintln!("{kind:?}: exact r⋆ = {r:.4}, Monte-Carlo slope {slope:.4} ({paths} paths)");
        assert!(
            (slope - r).abs() < 0.15 * r.abs().max(0.05),
            "{kind:?}: {slope} vs {r}"
        );
    }
}

#[test]
fn pareto_intervals_give_a_verdict_not_a_rate() {
    for (name, d, q, w, rate) in designs() {
        let r = process_rates(&d, &q, &w, &SamplingProcess::Pareto { rate, shape: 2.5 })
            .expect("verdict");
        assert!(
            r.ms_decay_rate.is_none() && !r.mean_square_stable,
            "{name}: {r:?}"
        );
        assert!(
            r.verdict.contains("diverges") || r.verdict.contains("no exponential rate"),
            "{name}: {}",
            r.verdict
        );
        if name.starts_with("example") {
            assert!(
                r.verdict.starts_with("diverges"),
                "unstable plants: {}",
                r.verdict
            );
        }
    }
}

#[test]
fn the_stationary_noise_floor_matches_the_monte_carlo_within_4_standard_errors() {
    // λ = 6 > 4 max Re eig 𝔄 = 3.2 in Example 1, so the fourth moment can stay finite.
    let mut s = scenario(EXAMPLE1);
    s.sampling.rate = 6.0;
    let sigma = 0.05;
    let sim = s.simulation.get_or_insert_with(Default::default);
    sim.measurement_noise = Some(sigma);
    let report = simulate(
        &s,
        &SimulationOverrides {
            paths: Some(4000),
            horizon: Some(40.0),
            step: Some(0.05),
            ..Default::default()
        },
    )
    .expect("simulates");
    let exact = report.stationary_ms_e_p.expect("a stationary floor");
    let traj = report.exact_ms_e_p.as_ref().expect("trajectory");
    let last = *traj.last().expect("points");
    assert!(
        (last - exact).abs() < 0.1 * exact,
        "the trajectory nears the floor: {last} vs {exact}"
    );
    let mc = *report.observer.statistics.ms_e_p.last().expect("MC");
    let se = *report
        .observer
        .statistics
        .ms_e_p_stderr
        .as_ref()
        .expect("stderr")
        .last()
        .expect("se");
    eprintln!(
        "σ = {sigma}: exact lim E‖e_p‖² = {exact:.5e}, Monte-Carlo {mc:.5e} ± {se:.1e}; κ = {:?}",
        report.noise_gain
    );
    assert!(
        (mc - last).abs() < 4.0 * se,
        "MC {mc} vs exact {last} at the horizon (se {se})"
    );
    assert!(
        report
            .noise_gain
            .is_some_and(|k| (k * sigma * sigma - exact).abs() < 1e-12 * exact)
    );
}
