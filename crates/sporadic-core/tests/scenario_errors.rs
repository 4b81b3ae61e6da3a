//! Bad input gets a named error: each validation error, NaN, wrong dimensions, λ ≤ 0, an
//! unstabilizable plant, a resonant exosystem, a partial regulator, unknown keys.

use sporadic_core::CancelToken;
use sporadic_core::CoreError;
use sporadic_core::job::{Job, prepare, run};
use sporadic_core::scenario::{Scenario, parse_scenario};

const EXAMPLE1: &str = include_str!("../../../assets/presets/example1.json");

/// Example 1 with one JSON value replaced (path of object keys, then the new value).
fn edited(path: &[&str], value: serde_json::Value) -> String {
    let mut v: serde_json::Value = serde_json::from_str(EXAMPLE1).expect("preset parses");
    let mut at = &mut v;
    for key in &path[..path.len() - 1] {
        at = at.get_mut(*key).expect("path exists");
    }
    let last = path[path.len() - 1];
    match value {
        serde_json::Value::Null => {
            at.as_object_mut().expect("object").remove(last);
        }
        value => {
            at.as_object_mut()
                .expect("object")
                .insert(last.to_string(), value);
        }
    }
    v.to_string()
}

fn error_of(text: &str) -> CoreError {
    match Scenario::from_json(text) {
        Err(e) => e,
        Ok((_, m)) => prepare(&m).expect_err("expected an error"),
    }
}

#[test]
fn wrong_dimensions_name_the_field_and_the_expected_shape() {
    let e = error_of(&edited(&["plant", "C"], serde_json::json!([[0.1, 0, 0]])));
    assert_eq!(e.to_string(), "plant.C: expected 1×2 (p × n_p), got 1×3");
    let e = error_of(&edited(
        &["plant", "E"],
        serde_json::json!([[1, 0], [0, 0], [0, 0]]),
    ));
    assert_eq!(e.to_string(), "plant.E: expected 2×2 (n_p × q), got 3×2");
    let e = error_of(&edited(&["plant", "F"], serde_json::json!([[0, 2, 1]])));
    assert_eq!(e.to_string(), "plant.F: expected 1×2 (p × q), got 1×3");
    let e = error_of(&edited(
        &["internal_model", "K"],
        serde_json::json!([[1, 0, 0]]),
    ));
    assert_eq!(
        e.to_string(),
        "internal_model.K: expected 1×2 (m × n_z), got 1×3"
    );
    let e = error_of(&edited(&["stabilizer", "B"], serde_json::json!([[1], [2]])));
    assert_eq!(
        e.to_string(),
        "stabilizer.B: expected 4×1 (n_ζ × m), got 2×1"
    );
}

#[test]
fn non_square_and_ragged_matrices_are_rejected() {
    let e = error_of(&edited(
        &["plant", "A"],
        serde_json::json!([[-2, 1, 0], [0, 0.8, 0]]),
    ));
    assert_eq!(e.to_string(), "plant.A: expected square n_p×n_p, got 2×3");
    let e = error_of(&edited(
        &["exosystem", "S"],
        serde_json::json!([[0, 1], [-1]]),
    ));
    assert!(
        e.to_string()
            .starts_with("exosystem.S: row 2 has 1 entries"),
        "{e}"
    );
    let e = error_of(&edited(&["plant", "B"], serde_json::json!([])));
    assert!(e.to_string().contains("plant.B: is empty"), "{e}");
}

#[test]
fn observer_of_the_wrong_size_is_named_once_n_is_known() {
    let e = error_of(&edited(
        &["observer"],
        serde_json::json!({"Q": [[1], [2]], "W": [[-1]]}),
    ));
    assert!(
        matches!(&e, CoreError::Shape { field, .. } if field == "observer.Q"),
        "{e}"
    );
    assert!(e.to_string().contains("expected 8×1 (n × p"), "{e}");
}

#[test]
fn nan_and_infinity_are_rejected() {
    let (mut s, _) = Scenario::from_json(EXAMPLE1).expect("valid");
    s.plant.a[1][0] = f64::NAN;
    assert_eq!(
        s.validate().unwrap_err().to_string(),
        "plant.A: entry (2, 1) is NaN: entries must be finite"
    );
    let (mut s, _) = Scenario::from_json(EXAMPLE1).expect("valid");
    s.exosystem.s[0][1] = f64::INFINITY;
    assert!(
        s.validate()
            .unwrap_err()
            .to_string()
            .starts_with("exosystem.S: entry (1, 2) is inf")
    );
    // JSON cannot spell NaN: a number too large to represent is a parse error.
    let e = error_of(
        &edited(&["sampling", "rate"], serde_json::json!(null))
            .replace("\"sampling\":{}", "\"sampling\":{\"rate\":1e999}"),
    );
    assert!(matches!(e, CoreError::Invalid { .. }), "{e}");
}

#[test]
fn non_positive_rates_are_rejected() {
    for bad in [0.0, -2.0] {
        let e = error_of(&edited(&["sampling", "rate"], serde_json::json!(bad)));
        assert_eq!(
            e.to_string(),
            format!("sampling.rate: must be a finite number > 0, got {bad}")
        );
    }
    let e = error_of(&edited(
        &["synthesis", "decay_rate"],
        serde_json::json!(-0.1),
    ));
    assert_eq!(
        e.to_string(),
        "synthesis.decay_rate: must be a finite number > 0, got -0.1"
    );
    let e = error_of(&edited(&["synthesis", "margin"], serde_json::json!(-1.0)));
    assert!(
        e.to_string()
            .starts_with("synthesis.margin: must be a finite number in [0, 1]")
    );
}

#[test]
fn unknown_keys_and_partial_parts_are_errors_with_their_path() {
    let e = error_of(&edited(&["plant", "X"], serde_json::json!([[1]])));
    assert!(
        matches!(&e, CoreError::Invalid { field, .. } if field == "plant.X"),
        "{e}"
    );
    assert!(e.to_string().contains("unknown field `X`"), "{e}");
    let e = error_of(&edited(&["internal_model", "K"], serde_json::json!(null)));
    assert!(e.to_string().contains("missing field `K`"), "{e}");
    assert!(
        matches!(&e, CoreError::Invalid { field, .. } if field == "internal_model"),
        "{e}"
    );
    let e = parse_scenario("{ \"plant\": ").unwrap_err();
    assert!(e.to_string().contains("not valid JSON"), "{e}");
    let e = error_of(&edited(&["internal_model"], serde_json::json!(null)));
    assert!(
        e.to_string()
            .starts_with("stabilizer: a given stabilizer needs the internal model"),
        "{e}"
    );
}

#[test]
fn unstabilizable_plant_is_a_named_assumption_error() {
    // The unstable mode 0.8 no longer reachable: B = [1; 0] only drives the stable state.
    let text = edited(&["plant", "B"], serde_json::json!([[1], [0]]));
    let text = {
        let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
        v["plant"]["A"] = serde_json::json!([[-2, 0], [0, 0.8]]);
        v.to_string()
    };
    let e = error_of(&text);
    match &e {
        CoreError::Assumption {
            name,
            fields,
            detail,
        } => {
            assert_eq!(name, "stabilizable (A_p, B_p)");
            assert_eq!(fields, &["plant.A", "plant.B"], "the matrices involved");
            assert!(detail.contains("s = 0.8"), "{detail}");
            assert!(e.to_string().contains("[plant.A, plant.B]"), "{e}");
        }
        other => panic!("expected an assumption error, got {other}"),
    }
}

#[test]
fn resonant_exosystem_is_a_named_assumption_error() {
    // (s² + 1)/((s + 1)(s + 2)(s + 3)) has zeros at ±i, exactly the exosystem's modes.
    let text = r#"{
      "plant": { "A": [[0, 1, 0], [0, 0, 1], [-6, -11, -6]], "B": [[0], [0], [1]],
                 "E": [[0, 0], [0, 0], [0, 0]], "C": [[1, 0, 1]], "F": [[1, 0]] },
      "exosystem": { "S": [[0, 1], [-1, 0]] },
      "sampling": { "rate": 2 }
    }"#;
    match error_of(text) {
        CoreError::Assumption { name, detail, .. } => {
            assert!(name.starts_with("non-resonance"), "{name}");
            assert!(detail.contains("resonance at s = ±1i"), "{detail}");
        }
        other => panic!("expected an assumption error, got {other}"),
    }
}

#[test]
fn exponentially_growing_exosystem_is_refused() {
    let text = edited(
        &["exosystem", "S"],
        serde_json::json!([[0.5, 1], [-1, 0.5]]),
    );
    match error_of(&text) {
        CoreError::Assumption { name, .. } => assert_eq!(name, "exosystem S neutrally stable"),
        other => panic!("expected an assumption error, got {other}"),
    }
}

#[test]
fn sizes_beyond_the_documented_limits_are_refused() {
    let n = 13;
    let a: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { -1.0 } else { 0.0 }).collect())
        .collect();
    let text = edited(&["plant", "A"], serde_json::json!(a));
    let e = error_of(&text);
    assert!(
        e.to_string().contains("n_p = 13 exceeds the limit of 12"),
        "{e}"
    );
}

#[test]
fn synth_without_a_decay_rate_names_synthesis_decay_rate() {
    let (mut s, _) = Scenario::from_json(EXAMPLE1).expect("valid");
    s.synthesis = None;
    let job = Job::Synthesize {
        scenario: s,
        sampling_rate: None,
        decay_rate: None,
    };
    let e = run(&job, &CancelToken::new(), &mut |_| {}).unwrap_err();
    assert!(
        matches!(&e, CoreError::Invalid { field, .. } if field == "synthesis.decay_rate"),
        "{e}"
    );
}

#[test]
fn a_cancelled_job_stops_with_cancelled() {
    let (s, _) = Scenario::from_json(EXAMPLE1).expect("valid");
    let cancel = CancelToken::new();
    cancel.cancel();
    let job = Job::Curve {
        scenario: s,
        decay_from: 0.02,
        decay_to: 0.12,
        points: 25,
        threads: Some(2),
        optimized: false,
    };
    assert_eq!(
        run(&job, &cancel, &mut |_| {}).unwrap_err(),
        CoreError::Cancelled
    );
}

#[test]
fn jobs_round_trip_through_json() {
    let (s, _) = Scenario::from_json(EXAMPLE1).expect("valid");
    let job = Job::MinRate {
        scenario: s,
        decay_rate: 0.1,
    };
    let text = serde_json::to_string(&job).expect("serializes");
    let back: Job = serde_json::from_str(&text).expect("parses");
    assert_eq!(back, job);
}
