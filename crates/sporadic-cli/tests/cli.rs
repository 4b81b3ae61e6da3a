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
    // LMI (23)'s infimum at the scenario's γ = 0.1 from the modes 0.8 and ±i: 1.6 + 3γ.
    let bound = &v["lmi_rate_bound"];
    assert_eq!(bound["decay_rate"], 0.1);
    assert_eq!(bound["infimum"], true);
    assert!((bound["sampling_rate"].as_f64().expect("bound") - 1.9).abs() < 1e-8);
}

#[test]
fn check_reports_the_refuted_infimum_of_lmi_23_for_two_outputs() {
    let (code, v, _) = run(&["check", &preset("two-output")]);
    assert_eq!(code, 0);
    // At the scenario's γ = 0.05: 1 + 4γ, refuted 10⁻⁶ below (docs/math.md §7), where the
    // modes alone give max(1 + γ, (1 + 7γ)/2) = 1.05.
    let bound = &v["lmi_rate_bound"];
    assert_eq!(bound["decay_rate"], 0.05);
    assert_eq!(bound["infimum"], true);
    let lam = bound["sampling_rate"].as_f64().expect("bound");
    assert!(lam < 1.2 && lam > 1.2 * (1.0 - 2e-6), "{lam}");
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
    assert_eq!(one.stdout, two.stdout, "byte-identical answers");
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

#[test]
fn simulate_answers_json_with_the_documented_keys_and_csv() {
    let (code, v, _) = run(&[
        "simulate",
        &preset("example1-published"),
        "--paths",
        "16",
        "--horizon",
        "2",
        "--baseline",
        "zoh",
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0);
    for key in [
        "time",
        "mean_e_p",
        "exact_mean_e_p",
        "stderr_e_p",
        "quantiles",
        "ms_chi_tilde_mc",
        "ms_chi_tilde_exact",
        "sample_times",
        "max_gap",
        "paths",
        "seed",
        "process",
        "baseline",
        "version",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
    assert_eq!(v["time"].as_array().expect("grid").len(), 201);
    assert_eq!(v["paths"], 16);
    assert!(v["baseline"]["mean_e_p"].is_array());
    for q in ["p05", "p50", "p95"] {
        assert_eq!(v["quantiles"][q].as_array().expect("quantile").len(), 201);
    }
    let out = cli()
        .args([
            "simulate",
            &preset("example1-published"),
            "--paths",
            "8",
            "--horizon",
            "1",
            "--format",
            "csv",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("time,mean_e_p_0,exact_mean_e_p_0,p05_0,p50_0,p95_0")
    );
    assert_eq!(lines.count(), 101);
}

#[test]
fn simulate_output_does_not_depend_on_threads_and_non_poisson_is_flagged() {
    let base = |t: &str| {
        cli()
            .args([
                "simulate",
                &preset("example1-published"),
                "--paths",
                "40",
                "--horizon",
                "2",
                "--threads",
                t,
            ])
            .output()
            .expect("runs")
    };
    assert_eq!(base("1").stdout, base("2").stdout);
    let (code, v, _) = run(&[
        "simulate",
        &preset("example1-published"),
        "--paths",
        "4",
        "--horizon",
        "1",
        "--process",
        "erlang",
        "--shape",
        "2",
    ]);
    assert_eq!(code, 0);
    assert_eq!(v["outside_theory"], true);
    assert!(v["exact_mean_e_p"].is_null() && v["ms_chi_tilde_exact"].is_null());
    let (code, _, err) = run(&["simulate", &preset("example1-published"), "--paths", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("simulation.paths"), "{err}");
    let (code, _, err) = run(&["simulate", &preset("example1-published"), "--step", "-0.01"]);
    assert_eq!(code, 2);
    assert!(err.contains("simulation.step"), "{err}");
}

#[test]
fn flags_are_validated_before_any_work_and_name_their_flag() {
    for value in ["0", "inf", "NaN", "1e309", "-1"] {
        let (code, v, err) = run(&["synth", &preset("example1"), "--sampling-rate", value]);
        assert_eq!(code, 2, "--sampling-rate {value}: {err}");
        assert!(v.is_null());
        assert!(err.contains("sampling.rate (--sampling-rate)"), "{err}");
    }
    let (code, _, err) = run(&["synth", &preset("example1"), "--decay-rate", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("synthesis.decay_rate (--decay-rate)"), "{err}");
    let (code, _, err) = run(&["simulate", &preset("example1"), "--displayed-paths", "17"]);
    assert_eq!(code, 2, "a documented limit is refused, not clamped");
    assert!(
        err.contains("(--displayed-paths): must be at most 16"),
        "{err}"
    );
    for cmd in [
        vec!["simulate", "--threads", "0"],
        vec![
            "curve",
            "--decay-from",
            "0.05",
            "--decay-to",
            "0.1",
            "--points",
            "2",
            "--threads",
            "0",
        ],
    ] {
        let mut args = vec![cmd[0]];
        let p = preset("example1");
        args.push(&p);
        args.extend(&cmd[1..]);
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(err.contains("threads (--threads): must be ≥ 1"), "{err}");
    }
}

#[test]
fn an_unstable_given_stabilizer_is_a_result_with_exit_0() {
    let text = std::fs::read_to_string(preset("example1-published")).expect("preset");
    let mut v: Value = serde_json::from_str(&text).expect("json");
    v["stabilizer"]["A"][0][0] = serde_json::json!(20.0);
    let path = temp_file("unstable_stabilizer.json", &v.to_string());
    let (code, out, err) = run(&["verify", path.to_str().expect("path")]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out["mean_square_stable"], false);
    assert!(out["full_loop_ms_decay_rate"].as_f64().expect("rate") < 0.0);
    assert!(
        out["verdict"]
            .as_str()
            .expect("verdict")
            .contains("rightmost eigenvalue"),
        "{out}"
    );
}

#[test]
fn optimize_reports_the_lmi_start_the_optimized_rate_and_the_bound() {
    let (code, v, err) = run(&["optimize", &preset("example1")]);
    assert_eq!(code, 0, "{err}");
    let lmi = v["lmi_ms_decay_rate"].as_f64().expect("lmi rate");
    let opt = v["ms_decay_rate"].as_f64().expect("optimized rate");
    let bound = v["necessary_decay_rate"].as_f64().expect("bound");
    assert!(lmi <= opt && opt <= bound, "{lmi} {opt} {bound}");
    assert_eq!(v["verified_ms_decay_rate"].as_f64(), Some(opt));
    for key in [
        "Q",
        "W",
        "evaluations",
        "time",
        "full_loop_ms_decay_rate",
        "process",
    ] {
        assert!(!v[key].is_null(), "{key}");
    }
    // Under periodic sampling, with a gain bound.
    let (code, v, err) = run(&[
        "optimize",
        &preset("example1"),
        "--process",
        "periodic",
        "--gain-bound",
        "2000",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(v["gain_bound"].as_f64(), Some(2000.0));
    assert!(v["ms_decay_rate"].as_f64().is_some() || v["deadbeat"] == true);
    // Pareto has no rate to optimize; a bad bound names its flag.
    let (code, _, err) = run(&[
        "optimize",
        &preset("example1"),
        "--process",
        "pareto",
        "--shape",
        "2.5",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("simulation.process"), "{err}");
    let (code, _, err) = run(&["optimize", &preset("example1"), "--gain-bound", "-1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("gain_bound (--gain-bound)"), "{err}");
}

#[test]
fn robustness_gives_a_rate_per_rate_and_process_and_a_csv() {
    let (code, v, err) = run(&[
        "robustness",
        &preset("example1"),
        "--rate-from",
        "0.5",
        "--rate-to",
        "8",
        "--points",
        "5",
    ]);
    assert_eq!(code, 0, "{err}");
    let points = v["points"].as_array().expect("points");
    assert_eq!(points.len(), 5 * 5, "five rates × five processes");
    assert!(points.iter().all(|p| p["mean_square_stable"].is_boolean()));
    let pareto = points
        .iter()
        .find(|p| p["process"] == "pareto")
        .expect("pareto");
    assert!(pareto["ms_decay_rate"].is_null() && pareto["verdict"].is_string());
    assert_eq!(v["ranges"].as_array().map(Vec::len), Some(5));
    let out = cli()
        .args([
            "robustness",
            &preset("example1"),
            "--rate-from",
            "0.5",
            "--rate-to",
            "8",
            "--points",
            "3",
            "--format",
            "csv",
        ])
        .output()
        .expect("runs");
    let csv = String::from_utf8_lossy(&out.stdout);
    assert!(csv.starts_with("sampling_rate,process,ms_decay_rate,mean_square_stable\n"));
    assert_eq!(csv.lines().count(), 1 + 15);
    let (code, _, err) = run(&[
        "robustness",
        &preset("example1"),
        "--rate-from",
        "5",
        "--rate-to",
        "1",
        "--points",
        "3",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("rate_to (--rate-to)"), "{err}");
}

#[test]
fn verify_and_simulate_add_the_process_keys_equal_to_the_poisson_ones() {
    let (code, v, err) = run(&["verify", &preset("example1-published")]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        v["process_ms_decay_rate"].as_f64(),
        v["ms_decay_rate"].as_f64()
    );
    assert_eq!(
        v["process_mean_decay_rate"].as_f64(),
        v["mean_decay_rate"].as_f64()
    );
    assert!(v["process"].is_object() && v["process_verdict"].is_string());
    let (code, v, err) = run(&[
        "simulate",
        &preset("example1-published"),
        "--paths",
        "20",
        "--horizon",
        "2",
        "--process",
        "pareto",
        "--shape",
        "2.5",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(v["process_ms_decay_rate"].is_null(), "no rate under Pareto");
    assert_eq!(v["process_mean_square_stable"], false);
    assert!(
        v["process_verdict"]
            .as_str()
            .is_some_and(|s| s.starts_with("diverges"))
    );
}

#[test]
fn curve_optimized_adds_an_exact_optimal_rate_between_the_bound_and_the_lmi() {
    let (code, v, err) = run(&[
        "curve",
        &preset("example1"),
        "--decay-from",
        "0.05",
        "--decay-to",
        "0.1",
        "--points",
        "2",
        "--optimized",
    ]);
    assert_eq!(code, 0, "{err}");
    for p in v["points"].as_array().expect("points") {
        let lmi = p["sampling_rate_min"].as_f64().expect("lmi");
        let opt = p["sampling_rate_min_optimized"]
            .as_f64()
            .expect("optimized");
        let bound = p["necessary_sampling_rate"].as_f64().expect("bound");
        assert!(bound <= opt && opt <= lmi, "{bound} {opt} {lmi}");
    }
}
