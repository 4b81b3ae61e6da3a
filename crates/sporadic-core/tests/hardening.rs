//! One test per class of the adversarial findings: unbounded work, validation in one place,
//! eigenvalues of textbook matrices, searches that agree with the solver they use, no silent
//! non-finite number, and the right kind of error. Work is asserted by what was counted or
//! refused, never by wall time.

mod common;

use common::{EXAMPLE1, EXAMPLE1_PUBLISHED, EXAMPLE2, model, prepared, scenario, simulate};
use serde_json::{Value, json};
use sporadic_core::finite::first_non_finite;
use sporadic_core::job::{Job, JobOutput, run};
use sporadic_core::scenario::{ProcessKind, parse_scenario};
use sporadic_core::synthesis::{Verdict, curve, min_rate, synthesize};
use sporadic_core::{
    CancelToken, CoreError, DecayRate, ErrorKind, SamplingRate, Scenario, SimulationOverrides,
};

/// A preset with some JSON values replaced: (path of keys, new value).
fn edited(text: &str, edits: &[(&[&str], Value)]) -> Scenario {
    let mut v: Value = serde_json::from_str(text).expect("preset");
    for (path, value) in edits {
        let mut at = &mut v;
        for key in &path[..path.len() - 1] {
            at = at.get_mut(*key).expect("path");
        }
        at[path[path.len() - 1]] = value.clone();
    }
    parse_scenario(&v.to_string()).expect("parses")
}

fn field_of(e: &CoreError) -> String {
    e.field().unwrap_or_default().to_string()
}

fn run_job(job: Job) -> Result<JobOutput, CoreError> {
    run(&job, &CancelToken::new(), &mut |_| {})
}

// 1. Unbounded work and memory -------------------------------------------------------------

#[test]
fn a_huge_rate_is_refused_before_any_sample_is_drawn() {
    for rate in [1e5, 1e9] {
        let s = edited(EXAMPLE1_PUBLISHED, &[(&["sampling", "rate"], json!(rate))]);
        let e = simulate(&s, &SimulationOverrides::default()).expect_err("refused");
        assert_eq!(field_of(&e), "simulation.step", "{e}");
        assert!(e.to_string().contains("samples per grid step"), "{e}");
    }
    // The expected count λ × horizon × paths is checked before drawing too.
    let s = edited(
        EXAMPLE1_PUBLISHED,
        &[
            (&["sampling", "rate"], json!(500.0)),
            (&["simulation", "step"], json!(0.001)),
        ],
    );
    let e = simulate(
        &s,
        &SimulationOverrides {
            paths: Some(1000),
            ..Default::default()
        },
    )
    .expect_err("refused");
    assert_eq!(field_of(&e), "simulation.paths", "{e}");
}

#[test]
fn a_pareto_shape_near_one_stops_at_the_counted_cap() {
    let s = scenario(EXAMPLE1_PUBLISHED);
    let o = SimulationOverrides {
        process: Some(ProcessKind::Pareto),
        shape: Some(1.000001),
        ..Default::default()
    };
    let e = simulate(&s, &o).expect_err("capped while drawing");
    assert_eq!(field_of(&e), "simulation.process.shape", "{e}");
    assert!(e.to_string().contains("more than 64 samples"), "{e}");
}

#[test]
fn verify_enforces_the_grid_limit_simulate_does() {
    let s = edited(
        EXAMPLE1_PUBLISHED,
        &[(&["simulation", "horizon"], json!(20000.0))],
    );
    let e = run_job(Job::Verify { scenario: s }).expect_err("refused");
    assert_eq!(field_of(&e), "simulation.step", "{e}");
}

#[test]
fn a_huge_given_internal_model_is_refused_at_validation() {
    let n = 400;
    let mut v: Value = serde_json::from_str(EXAMPLE1).expect("preset");
    v["internal_model"] = json!({
        "G1": vec![vec![0.0; n]; n], "G2": vec![vec![1.0]; n], "K": vec![vec![1.0; n]]
    });
    v.as_object_mut().expect("object").remove("stabilizer");
    let e = Scenario::from_json(&v.to_string()).expect_err("refused");
    assert_eq!(field_of(&e), "internal_model.G1", "{e}");
    assert!(e.to_string().contains("exceeds the limit of 24"), "{e}");
}

// 2. The whole scenario validated once, before any command ----------------------------------

#[test]
fn every_job_refuses_an_invalid_simulation_section() {
    let bad: &[(&[&str], Value, &str)] = &[
        (&["simulation", "step"], json!(-1.0), "simulation.step"),
        (&["simulation", "paths"], json!(0), "simulation.paths"),
        (
            &["simulation", "initial", "x_p"],
            json!([1.0]),
            "simulation.initial.x_p",
        ),
        (
            &["simulation", "process"],
            json!({"kind": "erlang", "shape": 0.5}),
            "simulation.process.shape",
        ),
        (
            &["simulation", "measurement_noise"],
            json!(-3.0),
            "simulation.measurement_noise",
        ),
        (
            &["simulation", "true_plant"],
            json!({"A": [[1]], "B": [[1]], "E": [[1, 0]], "C": [[1]], "F": [[1, 0]]}),
            "simulation.true_plant",
        ),
    ];
    for (path, value, field) in bad {
        let s = edited(EXAMPLE1, &[(path, value.clone())]);
        for job in [
            Job::Check {
                scenario: s.clone(),
            },
            Job::Synthesize {
                scenario: s.clone(),
                sampling_rate: None,
                decay_rate: None,
            },
            Job::MaxDecay {
                scenario: s.clone(),
                sampling_rate: None,
            },
        ] {
            let name = job.name();
            let e = run_job(job).expect_err("refused");
            assert_eq!(&field_of(&e), field, "{name}: {e}");
            assert_eq!(e.kind(), ErrorKind::Input);
        }
    }
}

#[test]
fn overrides_are_validated_before_the_design_and_a_limit_is_refused_not_clamped() {
    let s = scenario(EXAMPLE1);
    for rate in [0.0, f64::INFINITY, f64::NAN, -2.0] {
        let e = run_job(Job::Synthesize {
            scenario: s.clone(),
            sampling_rate: Some(rate),
            decay_rate: None,
        })
        .expect_err("refused");
        assert_eq!(field_of(&e), "sampling.rate");
    }
    let e = run_job(Job::MinRate {
        scenario: s.clone(),
        decay_rate: 0.0,
    })
    .expect_err("refused");
    assert_eq!(field_of(&e), "synthesis.decay_rate");
    let e = simulate(
        &scenario(EXAMPLE1_PUBLISHED),
        &SimulationOverrides {
            displayed_paths: Some(17),
            ..Default::default()
        },
    )
    .expect_err("refused, not clamped");
    assert_eq!(field_of(&e), "simulation.displayed_paths");
    // --threads 0 means the same everywhere: an error naming `threads`.
    let e = simulate(
        &scenario(EXAMPLE1_PUBLISHED),
        &SimulationOverrides {
            threads: Some(0),
            ..Default::default()
        },
    )
    .expect_err("refused");
    assert_eq!(field_of(&e), "threads");
    let e = run_job(Job::Curve {
        scenario: s,
        decay_from: 0.05,
        decay_to: 0.1,
        points: 2,
        threads: Some(0),
        optimized: false,
    })
    .expect_err("refused");
    assert_eq!(field_of(&e), "threads");
}

#[test]
fn an_array_never_stands_for_an_object_and_syntax_errors_have_a_line() {
    let mut v: Value = serde_json::from_str(EXAMPLE1).expect("preset");
    let p = v["plant"].clone();
    v["plant"] = json!([p["A"], p["B"], p["E"], p["C"], p["F"]]);
    let e = parse_scenario(&v.to_string()).expect_err("refused");
    assert_eq!(field_of(&e), "plant", "{e}");
    assert!(e.to_string().contains("must be a JSON object"), "{e}");
    let e = parse_scenario("[1, 2, 3]").expect_err("refused");
    assert_eq!(field_of(&e), "scenario");
    let e = parse_scenario("{\"plant\": {\"A\": [[1, 2]\n  \"B\": 3}").expect_err("refused");
    assert!(e.to_string().contains("line 2 column 3"), "{e}");
}

// 3. Eigenvalues of textbook matrices --------------------------------------------------------

#[test]
fn a_triple_integrator_tracking_a_constant_is_checked_and_designed() {
    let text = r#"{
      "plant": {"A": [[0,1,0],[0,0,1],[0,0,0]], "B": [[0],[0],[1]], "E": [[0],[0],[0]],
                "C": [[1,0,0]], "F": [[1]]},
      "exosystem": {"S": [[0]]}, "sampling": {"rate": 5}, "synthesis": {"decay_rate": 0.1}
    }"#;
    let s = parse_scenario(text).expect("parses");
    let Ok(JobOutput::Check(c)) = run_job(Job::Check {
        scenario: s.clone(),
    }) else {
        panic!("check runs")
    };
    assert!(c.assumptions.iter().all(|a| a.holds), "{:?}", c.assumptions);
    assert!(c.design_error.is_none() && c.extended_closed_loop_decay.expect("designed") > 0.0);
    let Ok(JobOutput::Synthesis(r)) = run_job(Job::Synthesize {
        scenario: s,
        sampling_rate: None,
        decay_rate: None,
    }) else {
        panic!("synth runs")
    };
    assert!(r.feasible && r.verified);
}

#[test]
fn extreme_rates_either_work_or_are_refused_as_input_never_as_internal_errors() {
    let s = scenario(EXAMPLE1);
    for (rate, decay) in [(Some(1e12), Some(0.1)), (None, Some(1e-300))] {
        match run_job(Job::Synthesize {
            scenario: s.clone(),
            sampling_rate: rate,
            decay_rate: decay,
        }) {
            Ok(JobOutput::Synthesis(r)) => {
                assert!(first_non_finite(&r).is_none());
                assert!(!r.feasible || r.verified, "{r:?}");
            }
            Ok(other) => panic!("{other:?}"),
            Err(e) => assert_eq!(e.kind(), ErrorKind::Input, "{e}"),
        }
    }
}

// 4. Searches that agree with the solver they use --------------------------------------------

#[test]
fn min_rate_is_the_smallest_certified_lambda_and_synth_one_percent_below_does_not_certify() {
    for text in [EXAMPLE1, EXAMPLE2] {
        let (m, d) = prepared(text);
        let gamma = DecayRate(0.1);
        let r = min_rate(&d, gamma, m.margin, &CancelToken::new()).expect("runs");
        let lam = r.sampling_rate_min.expect("reachable");
        for s in r.steps.iter().filter(|s| s.verdict == Verdict::Certified) {
            assert!(
                s.sampling_rate >= lam,
                "certified {} below {lam}",
                s.sampling_rate
            );
        }
        let [lo, hi] = r.sampling_rate_bracket.expect("bracket");
        assert!(lo <= hi && hi == lam && lo >= r.necessary_sampling_rate);
        let below = synthesize(&d, SamplingRate(0.99 * lam), gamma, m.margin).expect("runs");
        assert!(!below.feasible, "synth certifies 1 % below λ_min = {lam}");
        assert!(r.design.feasible && r.design.verified);
    }
}

#[test]
fn synth_at_a_searchs_lambda_min_certifies_as_the_search_did() {
    // two-output at γ = 0.1: its λ_min is certified in the coordinates of a point above it;
    // in the design's own coordinates the solver stalls there, and synth used to say
    // "not feasible" at the λ the search had just certified.
    let (m, d) = prepared(common::TWO_OUTPUT_PRESET);
    let gamma = DecayRate(0.1);
    let r = min_rate(&d, gamma, m.margin, &CancelToken::new()).expect("runs");
    let lam = r.sampling_rate_min.expect("reachable");
    let at = synthesize(&d, SamplingRate(lam), gamma, m.margin).expect("runs");
    assert!(at.feasible && at.verified, "synth at λ_min = {lam}");
    let below = synthesize(&d, SamplingRate(0.99 * lam), gamma, m.margin).expect("runs");
    assert!(!below.feasible, "synth certifies 1 % below λ_min = {lam}");
}

#[test]
fn the_curve_never_decreases_and_its_repairs_are_certified() {
    let (m, d) = prepared(EXAMPLE1);
    let grid = sporadic_core::synthesis::DecayGrid {
        from: 0.02,
        to: 0.3,
        points: 8,
    };
    let one = curve(&d, grid, m.margin, 1, &CancelToken::new(), &mut |_| {}).expect("runs");
    let two = curve(&d, grid, m.margin, 2, &CancelToken::new(), &mut |_| {}).expect("runs");
    assert_eq!(
        one, two,
        "independent points: identical for any thread count"
    );
    let lams: Vec<f64> = one
        .points
        .iter()
        .map(|p| p.sampling_rate_min.expect("reachable"))
        .collect();
    assert!(lams.windows(2).all(|w| w[0] <= w[1]), "{lams:?}");
    for p in &one.points {
        assert!(p.ms_decay_rate.expect("exact") >= p.decay_rate * (1.0 - 1e-6));
    }
}

// 5. No silent null --------------------------------------------------------------------------

#[test]
fn a_diverging_loop_ends_its_arrays_at_diverged_at_and_carries_no_non_finite_number() {
    // W = +5: the observer's innovation flow is unstable.
    let s = edited(EXAMPLE1_PUBLISHED, &[(&["observer", "W"], json!([[5.0]]))]);
    let r = simulate(
        &s,
        &SimulationOverrides {
            paths: Some(40),
            baseline: Some(sporadic_core::scenario::Baseline::Zoh),
            ..Default::default()
        },
    )
    .expect("a diverging run is a result");
    assert!(first_non_finite(&r).is_none());
    let t = r.observer.diverged_at.expect("it diverged");
    assert_eq!(r.time.len(), r.observer.statistics.mean_e_p.len());
    assert_eq!(r.last_finite_time, r.time.last().copied());
    assert!(r.last_finite_time.expect("some time is kept") < t);
    assert!(r.notes.iter().any(|n| n.contains("diverged")));
    // Noise (or any entry) of 1e300 would overflow at once: refused by a documented limit.
    let noisy = edited(
        EXAMPLE1_PUBLISHED,
        &[(&["simulation", "measurement_noise"], json!(1e300))],
    );
    let e = simulate(&noisy, &SimulationOverrides::default()).expect_err("refused");
    assert_eq!(field_of(&e), "simulation.measurement_noise", "{e}");
    let huge = edited(
        EXAMPLE1_PUBLISHED,
        &[(&["observer", "W"], json!([[1e300]]))],
    );
    let e = huge.validate().expect_err("refused");
    assert!(e.to_string().contains("at most 1e12"), "{e}");
}

#[test]
fn undefined_statistics_are_omitted_with_a_note() {
    let r = simulate(
        &scenario(EXAMPLE1_PUBLISHED),
        &SimulationOverrides {
            paths: Some(1),
            horizon: Some(0.1),
            ..Default::default()
        },
    )
    .expect("runs");
    assert!(r.observer.statistics.stderr_e_p.is_none());
    assert!(r.notes.iter().any(|n| n.contains("One path")));
    if r.gap_histogram.samples == 0 {
        assert!(r.gap_histogram.mean_gap.is_none());
    }
    assert!(first_non_finite(&r).is_none());
}

// 6. The right kind of error, the right words ------------------------------------------------

#[test]
fn an_unstable_given_stabilizer_is_a_verdict_not_an_error() {
    let s = edited(
        EXAMPLE1_PUBLISHED,
        &[(&["stabilizer", "A"], {
            let mut v: Value = serde_json::from_str(EXAMPLE1_PUBLISHED).expect("preset");
            v["stabilizer"]["A"][0][0] = json!(20.0);
            v["stabilizer"]["A"].clone()
        })],
    );
    let Ok(JobOutput::Verify(v)) = run_job(Job::Verify { scenario: s }) else {
        panic!("verify answers")
    };
    assert!(!v.mean_square_stable && v.full_loop_ms_decay_rate < 0.0);
    assert!(v.extended_closed_loop_decay < 0.0);
    assert!(v.verdict.contains("not Hurwitz"), "{}", v.verdict);
    assert!(first_non_finite(&v).is_none());
}

#[test]
fn a_blocking_assumption_names_the_matrices_involved() {
    let s = edited(
        EXAMPLE1,
        &[
            (&["plant", "B"], json!([[1], [0]])),
            (&["plant", "A"], json!([[-2, 0], [0, 0.8]])),
        ],
    );
    let m = s.validate().expect("valid");
    let e = sporadic_core::job::prepare(&m).expect_err("unstabilizable");
    assert!(e.to_string().contains("[plant.A, plant.B]"), "{e}");
    let _ = model(EXAMPLE1);
}
