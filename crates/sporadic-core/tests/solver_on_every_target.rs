//! The SDP path (clarabel over the project's pure-Rust BLAS/LAPACK) gives the same answer
//! natively and in wasm32 where clarabel factors with QDLDL on both (Example 1), and agrees to
//! the documented 1e-4 where natively it factors with faer (`two-output`; ARCHITECTURE.md,
//! "Determinism across targets"): this file runs as a normal test and, under
//! `wasm-bindgen-test-runner` (node), as a wasm test.

mod common;

use nalgebra::DMatrix;
use sporadic_core::linalg::{spectral_abscissa, symmetric_eigenvalues};
use sporadic_core::lmi::lyapunov_decay_certificate;

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

/// A non-normal Hurwitz 8 × 8 matrix with decay exactly 0.5: block upper triangular with
/// eigenvalues −0.5 ± 2i, −1.5 ± 0.5i, −0.8, −1, −2, −3.
fn hurwitz_8x8() -> DMatrix<f64> {
    let mut a = DMatrix::zeros(8, 8);
    for (k, (re, im)) in [(-0.5, 2.0), (-1.5, 0.5)].into_iter().enumerate() {
        let i = 2 * k;
        a[(i, i)] = re;
        a[(i + 1, i + 1)] = re;
        a[(i, i + 1)] = im;
        a[(i + 1, i)] = -im;
    }
    for (i, d) in [(4, -0.8), (5, -1.0), (6, -2.0), (7, -3.0)] {
        a[(i, i)] = d;
    }
    for j in 0..8 {
        for i in 0..j {
            if a[(i, j)] == 0.0 {
                a[(i, j)] = 0.3 * ((i + 2 * j) % 5) as f64 - 0.6;
            }
        }
    }
    a
}

fn log(msg: String) {
    #[cfg(target_arch = "wasm32")]
    wasm_bindgen_test::console_log!("{msg}");
    #[cfg(not(target_arch = "wasm32"))]
    println!("{msg}");
}

#[test]
fn lyapunov_lmi_feasible_below_decay_rate_and_infeasible_above_it() {
    let a = hurwitz_8x8();
    let decay = -spectral_abscissa(&a).expect("eigenvalues");
    assert!((decay - 0.5).abs() < 1e-9, "test matrix has decay {decay}");

    let below = lyapunov_decay_certificate(&a, 0.45, 1e-6).expect("solver runs");
    assert!(below.certified, "{below:?}");
    // Independent re-check of the returned P: AᵀP + PA + 2βP ⪯ 0 and P ⪰ I by eigenvalues.
    let p = DMatrix::from_fn(8, 8, |i, j| below.p.as_ref().expect("a point")[i][j]);
    let lmi = a.transpose() * &p + &p * &a + &p * 0.9;
    assert!(*symmetric_eigenvalues(&lmi).expect("eig").last().expect("8") < 0.0);
    assert!(symmetric_eigenvalues(&p).expect("eig")[0] >= 1.0 - 1e-6);
    log(format!(
        "lyapunov LMI at beta = 0.45: status {} in {} iterations, clarabel time {:.3} ms, max eig {:.3e}",
        below.solver.status,
        below.solver.iterations,
        below.solver.solve_time * 1e3,
        below.lmi_max_eigenvalue.unwrap_or(f64::NAN)
    ));

    let above = lyapunov_decay_certificate(&a, 0.55, 1e-6).expect("solver runs");
    assert!(!above.certified, "{above:?}");
    assert!(
        above.solver.claims_infeasible(),
        "status {}",
        above.solver.status
    );
}

use common::EXAMPLE1;
/// Q, W of Example 1 at (λ, γ) = (2, 0.1) as computed natively; regenerate with
/// `SPORADIC_UPDATE_GOLDEN=1 cargo test -p sporadic-core --test solver_on_every_target`.
const GOLDEN: &str = include_str!("fixtures/example1_synthesis.json");

/// The golden values as a lookup of number arrays by key; natively with
/// SPORADIC_UPDATE_GOLDEN set, writes `fresh` to tests/fixtures/`file` instead (None).
fn golden(text: &str, file: &str, fresh: serde_json::Value) -> Option<impl Fn(&str) -> Vec<f64>> {
    #[cfg(not(target_arch = "wasm32"))]
    if std::env::var_os("SPORADIC_UPDATE_GOLDEN").is_some() {
        let path = format!("{}/tests/fixtures/{file}", env!("CARGO_MANIFEST_DIR"));
        std::fs::write(path, fresh.to_string() + "\n").expect("write golden");
        return None;
    }
    let _ = (file, &fresh);
    let value: serde_json::Value = serde_json::from_str(text).expect("golden parses");
    Some(move |k: &str| -> Vec<f64> {
        value[k]
            .as_array()
            .expect("array")
            .iter()
            .map(|v| v.as_f64().expect("number"))
            .collect()
    })
}

fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().map(|x| x.abs()).fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// A report's matrix (rows) flattened row by row.
fn flat(rows: &Option<Vec<Vec<f64>>>) -> Vec<f64> {
    rows.as_ref()
        .expect("matrix")
        .iter()
        .flatten()
        .copied()
        .collect()
}

/// A verified synthesis of a preset at (λ, γ), with its Q and W flattened row by row.
fn verified_synthesis(
    text: &str,
    rate: f64,
    decay: f64,
) -> (
    sporadic_core::synthesis::SynthesisReport,
    Vec<f64>,
    Vec<f64>,
) {
    use sporadic_core::scenario::Scenario;
    let (_, model) = Scenario::from_json(text).expect("preset");
    let design = sporadic_core::design::design(&model).expect("design");
    let r = sporadic_core::synthesis::synthesize(
        &design,
        sporadic_core::SamplingRate(rate),
        sporadic_core::DecayRate(decay),
        model.margin,
    )
    .expect("runs");
    assert!(r.feasible && r.verified);
    let (q, w) = (flat(&r.q), flat(&r.w));
    (r, q, w)
}

/// The relative differences of Q and W to a golden file's (None when regenerating it).
fn q_w_difference_to_golden(text: &str, file: &str, q: &[f64], w: &[f64]) -> Option<(f64, f64)> {
    let get = golden(text, file, serde_json::json!({ "Q": q, "W": w }))?;
    Some((
        relative_difference(q, &get("Q")),
        relative_difference(w, &get("W")),
    ))
}

#[test]
fn example1_synthesis_gives_the_same_q_w_on_every_target() {
    let (r, q, w) = verified_synthesis(EXAMPLE1, 2.0, 0.1);
    log(format!(
        "example 1 synthesis: {} in {} iterations, clarabel time {:.3} ms, W = {:.6}",
        r.solver.status,
        r.solver.iterations,
        r.solver.solve_time * 1e3,
        w[0]
    ));
    let Some((dq, dw)) = q_w_difference_to_golden(GOLDEN, "example1_synthesis.json", &q, &w) else {
        return;
    };
    log(format!(
        "relative difference to the native golden values: Q {dq:.2e}, W {dw:.2e}"
    ));
    assert!(dq <= 1e-8 && dw <= 1e-8, "Q differs by {dq:e}, W by {dw:e}");
}

/// A search's probe of Example 1 at (λ, γ) = (2, 0.1) in the design's coordinates, and its
/// min-rate search at γ = 0.1, computed natively; regenerate with SPORADIC_UPDATE_GOLDEN=1
/// as above.
const GOLDEN_PROBES: &str = include_str!("fixtures/example1_probes.json");

/// The dense interior-point method (`ipm.rs`) uses + − × ÷ √ only, in a fixed order: its
/// point is the same, bit for bit, on every target. A search poses its later probes in a
/// certified point's coordinates, T1 𝔄 T1⁻¹ formed by nalgebra's products, which natively
/// run matrixmultiply's FMA kernels: λ_min comes out the same, and the design at it (a
/// probe's point, cond P ≈ 4e12) to 10⁻⁵ (measured: 8.5e-7).
#[test]
fn example1_probes_give_the_same_answers_on_every_target() {
    use sporadic_core::scenario::Scenario;
    use sporadic_core::{DecayRate, SamplingRate};
    let (_, model) = Scenario::from_json(EXAMPLE1).expect("preset");
    let design = sporadic_core::design::design(&model).expect("design");
    let lmi = sporadic_core::lmi::ObserverLmi::new(&design);
    let probe = lmi
        .probe(SamplingRate(2.0), DecayRate(0.1), model.margin)
        .expect("probes");
    assert!(probe.certified);
    assert_eq!(probe.solver.solver, sporadic_core::lmi::IPM_NAME);
    let (q, w) = probe.observer.expect("an observer");
    let (q, w) = (q.as_slice().to_vec(), w.as_slice().to_vec());
    let r = sporadic_core::synthesis::min_rate(
        &design,
        DecayRate(0.1),
        model.margin,
        &sporadic_core::CancelToken::new(),
    )
    .expect("runs");
    assert!(r.design.feasible && r.design.verified);
    let lambda = r.sampling_rate_min.expect("certified");
    let (mq, mw) = (flat(&r.design.q), flat(&r.design.w));
    log(format!(
        "example 1 probe at (2, 0.1): {} iterations, W = {:e}; min-rate at γ = 0.1: λ_min = {lambda}, {} steps",
        probe.solver.iterations,
        w[0],
        r.steps.len()
    ));
    let fresh = serde_json::json!({
        "probe_Q": q, "probe_W": w, "lambda_min": [lambda], "min_rate_Q": mq, "min_rate_W": mw
    });
    let Some(get) = golden(GOLDEN_PROBES, "example1_probes.json", fresh) else {
        return;
    };
    assert_eq!(q, get("probe_Q"), "the probe's Q, bit for bit");
    assert_eq!(w, get("probe_W"), "the probe's W, bit for bit");
    assert_eq!(lambda, get("lambda_min")[0], "the same λ_min");
    let (dq, dw) = (
        relative_difference(&mq, &get("min_rate_Q")),
        relative_difference(&mw, &get("min_rate_W")),
    );
    log(format!(
        "min-rate design vs the native golden values: Q {dq:.2e}, W {dw:.2e}"
    ));
    assert!(dq <= 1e-5 && dw <= 1e-5, "Q differs by {dq:e}, W by {dw:e}");
}

use common::EXAMPLE1_PUBLISHED;
/// Sample times and states of a short Monte-Carlo of Example 1, computed natively;
/// regenerate with SPORADIC_UPDATE_GOLDEN=1 as above.
const GOLDEN_SIM: &str = include_str!("fixtures/example1_simulation.json");

#[test]
fn example1_simulation_agrees_on_every_target() {
    use sporadic_core::SimulationOverrides;
    let scenario = common::scenario(EXAMPLE1_PUBLISHED);
    let o = SimulationOverrides {
        paths: Some(40),
        horizon: Some(4.0),
        displayed_paths: Some(2),
        threads: Some(1),
        ..Default::default()
    };
    let r = common::simulate(&scenario, &o).expect("runs");
    let shown = &r.observer.displayed[1];
    let e_p: Vec<f64> = shown.e_p.iter().map(|e| e[0]).collect();
    let mean: Vec<f64> = r
        .observer
        .statistics
        .mean_e_p
        .iter()
        .map(|e| e[0])
        .collect();
    let times = shown.sample_times.clone();
    let fresh = serde_json::json!({ "sample_times": times, "e_p": e_p, "mean_e_p": mean });
    let Some(get) = golden(GOLDEN_SIM, "example1_simulation.json", fresh) else {
        return;
    };
    assert_eq!(
        times,
        get("sample_times"),
        "identical sample instants (ChaCha8 + libm)"
    );
    let (de, dm) = (
        relative_difference(&e_p, &get("e_p")),
        relative_difference(&mean, &get("mean_e_p")),
    );
    log(format!(
        "simulation vs native golden: e_p {de:.2e}, mean {dm:.2e} relative; {} samples identical",
        times.len()
    ));
    assert!(
        de <= 1e-12 && dm <= 1e-12,
        "e_p differs by {de:e}, mean by {dm:e}"
    );
}

/// `two-output`'s Q, W at its (λ, γ) = (6, 0.05), computed natively (where clarabel factors
/// this LMI with faer); regenerate with SPORADIC_UPDATE_GOLDEN=1 as above.
const GOLDEN_TWO_OUTPUT: &str = include_str!("fixtures/two_output_synthesis.json");

/// The one synthesis whose KKT factorization differs between targets (ARCHITECTURE.md,
/// "Determinism across targets"): faer natively, QDLDL in wasm32. Both certify and verify,
/// and their Q, W agree to the documented 1e-4 relative (measured: 2e-5).
#[test]
fn two_output_synthesis_agrees_on_every_target_to_the_documented_tolerance() {
    use sporadic_core::sdp::KktFactorization;
    let (r, q, w) = verified_synthesis(common::TWO_OUTPUT_PRESET, 6.0, 0.05);
    let expected = if cfg!(target_arch = "wasm32") {
        KktFactorization::Qdldl
    } else {
        KktFactorization::Faer
    };
    assert_eq!(r.solver.linear_solver, Some(expected));
    let Some((dq, dw)) =
        q_w_difference_to_golden(GOLDEN_TWO_OUTPUT, "two_output_synthesis.json", &q, &w)
    else {
        return;
    };
    log(format!(
        "two-output synthesis ({expected}): relative difference to the native golden values Q {dq:.2e}, W {dw:.2e}"
    ));
    assert!(dq <= 1e-4 && dw <= 1e-4, "Q differs by {dq:e}, W by {dw:e}");
}
