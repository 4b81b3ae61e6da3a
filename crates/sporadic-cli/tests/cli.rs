//! The CLI contract of docs/scenario.md: one JSON object on stdout with `version` (and the
//! solver where one ran), human messages on stderr, exit 0 / 2 / 1, never a panic.

use assert_cmd::Command;
use serde_json::Value;

const PRESETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/presets");

fn preset(name: &str) -> String {
    format!("{PRESETS}/{name}.json")
}

fn cli() -> Command {
    Command::cargo_bin("sporadic-cli").expect("binary built")
}

/// Runs and returns (exit code, parsed stdout or Null, stderr).
fn run(args: &[&str]) -> (i32, Value, String) {
    let out = cli().args(args).output().expect("runs");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let value = serde_json::from_str(&stdout).unwrap_or(Value::Null);
    (
        out.status.code().unwrap_or(-1),
        value,
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

fn temp_file(name: &str, contents: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sporadic-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, contents).expect("write");
    path
}

#[test]
fn version_and_help() {
    let (code, _, _) = run(&["--help"]);
    assert_eq!(code, 0);
    let out = cli().arg("--version").output().expect("runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with("sporadic-cli 0.") && text.contains("clarabel"),
        "{text}"
    );
}

#[test]
fn check_reports_assumptions_dimensions_and_the_extended_closed_loop() {
    let (code, v, _) = run(&["check", &preset("example1")]);
    assert_eq!(code, 0);
    assert!(v["version"].is_string());
    assert_eq!(v["assumptions"].as_array().expect("list").len(), 4);
    assert!(
        v["assumptions"]
            .as_array()
            .expect("list")
            .iter()
            .all(|c| c["holds"] == true)
    );
    assert_eq!(v["dimensions"]["n"], 8);
    assert!((v["extended_closed_loop_decay"].as_f64().expect("decay") - 0.8).abs() < 1e-6);
    assert!(v["regulator_equations"]["x_p"].is_array());
}

#[test]
fn synth_answers_with_q_w_exact_rates_and_the_solver() {
    let (code, v, _) = run(&["synth", &preset("example1")]);
    assert_eq!(code, 0);
    assert_eq!(v["feasible"], true);
    assert_eq!(v["sampling_rate"], 2.0);
    assert_eq!(v["decay_rate"], 0.1);
    assert_eq!(v["Q"].as_array().expect("Q").len(), 8);
    assert!(v["ms_decay_rate"].as_f64().expect("exact") >= 0.1);
    assert!(v["full_loop_ms_decay_rate"].is_number());
    assert_eq!(v["solver"]["solver"], "clarabel");
    assert!(v["solver"]["iterations"].as_u64().expect("iterations") > 0);
    assert!(v["solver"]["solve_time"].is_number());
}

#[test]
fn an_infeasible_lmi_is_a_result_not_an_error() {
    // λ = 1 is below the bound γ + 2 max Re eig 𝔄 = 1.7 for every observer.
    let (code, v, _) = run(&["synth", &preset("example1"), "--sampling-rate", "1"]);
    assert_eq!(code, 0);
    assert_eq!(v["feasible"], false);
    assert!(v["Q"].is_null());
}

#[test]
fn max_decay_min_rate_and_curve() {
    let (code, v, _) = run(&["max-decay", &preset("example1")]);
    assert_eq!(code, 0);
    assert!(v["decay_rate_max"].as_f64().expect("γ_max") >= 0.1);
    let (code, v, _) = run(&["min-rate", &preset("example1"), "--decay-rate", "0.1"]);
    assert_eq!(code, 0);
    assert!(v["sampling_rate_min"].as_f64().expect("λ_min") <= 2.0);
    let (code, v, _) = run(&[
        "curve",
        &preset("example1"),
        "--decay-from",
        "0.02",
        "--decay-to",
        "0.12",
        "--points",
        "3",
    ]);
    assert_eq!(code, 0);
    let points = v["points"].as_array().expect("points");
    assert_eq!(points.len(), 3);
    assert_eq!(points[2]["decay_rate"], 0.12);
    for key in [
        "decay_rate",
        "sampling_rate_min",
        "ms_decay_rate",
        "necessary_sampling_rate",
    ] {
        assert!(points[0][key].is_number(), "{key}");
    }
    assert_eq!(v["solver"]["name"], "clarabel");
}

#[test]
fn curve_does_not_depend_on_the_thread_count() {
    let args = |t: &'static str| {
        vec![
            "curve".to_string(),
            preset("example1"),
            "--decay-from".into(),
            "0.05".into(),
            "--decay-to".into(),
            "0.1".into(),
            "--points".into(),
            "3".into(),
            "--threads".into(),
            t.into(),
        ]
    };
    let one = cli().args(args("1")).output().expect("runs");
    let two = cli().args(args("2")).output().expect("runs");
    let strip = |o: &std::process::Output| {
        let mut v: Value = serde_json::from_slice(&o.stdout).expect("json");
        v.as_object_mut().expect("object").remove("threads");
        v
    };
    assert_eq!(strip(&one), strip(&two));
}

#[test]
fn verify_of_the_published_designs() {
    let (code, v, _) = run(&["verify", &preset("example1-published")]);
    assert_eq!(code, 0);
    assert_eq!(v["mean_square_stable"], true);
    assert!(v["ms_decay_rate"].as_f64().expect("rate") > 0.1);
    let (code, v, _) = run(&["verify", &preset("example2-published")]);
    assert_eq!(code, 0, "an unstable design is a result");
    assert_eq!(v["mean_square_stable"], false);
    assert!(
        v["verdict"]
            .as_str()
            .expect("verdict")
            .starts_with("NOT mean-square stable")
    );
}

#[test]
fn invalid_input_exits_2_and_names_the_field() {
    let text = std::fs::read_to_string(preset("example1"))
        .expect("preset")
        .replace("[0.1, 0]", "[0.1, 0, 0]");
    let bad = temp_file("bad_c.json", &text);
    let (code, v, err) = run(&["check", bad.to_str().expect("path")]);
    assert_eq!(code, 2);
    assert!(v.is_null(), "nothing on stdout");
    assert!(
        err.contains("plant.C: expected 1×2 (p × n_p), got 1×3"),
        "{err}"
    );

    let corrupt = temp_file("corrupt.json", "{ \"plant\": [");
    let (code, _, err) = run(&["synth", corrupt.to_str().expect("path")]);
    assert_eq!(code, 2);
    assert!(err.contains("not valid JSON"), "{err}");

    let (code, _, err) = run(&["check", "/nonexistent/scenario.json"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read the scenario file"), "{err}");

    let (code, _, err) = run(&["synth", &preset("example1"), "--sampling-rate", "-2"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("sampling.rate (--sampling-rate): must be a finite number > 0"),
        "{err}"
    );

    let (code, _, err) = run(&["verify", &preset("example1")]);
    assert_eq!(code, 2);
    assert!(err.contains("observer"), "{err}");

    let (code, _, _) = run(&["frobnicate"]);
    assert_eq!(code, 2, "unknown subcommand is a usage error");
}

#[test]
fn synth_without_a_decay_rate_names_synthesis_decay_rate() {
    let text = std::fs::read_to_string(preset("example1")).expect("preset");
    let mut v: Value = serde_json::from_str(&text).expect("json");
    v.as_object_mut().expect("object").remove("synthesis");
    let path = temp_file("no_gamma.json", &v.to_string());
    let (code, _, err) = run(&["synth", path.to_str().expect("path")]);
    assert_eq!(code, 2);
    assert!(err.contains("synthesis.decay_rate"), "{err}");
}
