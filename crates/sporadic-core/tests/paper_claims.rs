//! The paper's claims (reference/paper-examples.json), checked on its two examples, and the
//! core's own guarantees: every synthesized design verified by its exact rate.

mod common;

use common::{EXAMPLE1, EXAMPLE1_PUBLISHED, EXAMPLE2, EXAMPLE2_PUBLISHED, model, prepared};
use nalgebra::DMatrix;
use sporadic_core::design::{design, stabilizer_state_matrix};
use sporadic_core::linalg::{block_diag, spectral_abscissa, symmetric_eigenvalues};
use sporadic_core::lmi::{ObserverLmi, observer_lmi_matrix};
use sporadic_core::moments::{
    error_flow, exact_rates, full_error_system, jump_reset, second_moment_generator,
    second_moment_trajectory,
};
use sporadic_core::synthesis::{MinRateMethod, max_decay, min_rate, synthesize};
use sporadic_core::{CancelToken, DecayRate, SamplingRate};

const LAMBDA_2: SamplingRate = SamplingRate(2.0);
const GAMMA_0_1: DecayRate = DecayRate(0.1);

fn rows(m: &DMatrix<f64>) -> String {
    format!("{m:.4}")
}

#[test]
fn printed_a_zeta_of_both_examples_follows_from_k_1_0() {
    for text in [EXAMPLE1, EXAMPLE2] {
        let m = model(text);
        let (g1, g2, k) = m
            .internal_model
            .clone()
            .expect("preset has the internal model");
        let (a_zeta, b_zeta, c_zeta, d_zeta) =
            m.stabilizer.clone().expect("preset has the stabilizer");
        assert_eq!(k, DMatrix::from_row_slice(1, 2, &[1.0, 0.0]));
        let rebuilt = stabilizer_state_matrix(&m.plant, &g1, &g2, &k, &b_zeta, &c_zeta, &d_zeta);
        assert!(
            (&rebuilt - &a_zeta).amax() < 1e-12,
            "A_ζ = A + B C_ζ − B_ζ C:\n{}\nprinted\n{}",
            rows(&rebuilt),
            rows(&a_zeta)
        );
    }
}

#[test]
fn example1_extended_closed_loop_is_hurwitz_and_property1_holds() {
    let d = design(&model(EXAMPLE1)).expect("design");
    // The paper states β = 0.1, a lower bound (docs/math.md §9): the actual decay is 0.8.
    assert!(
        d.extended_closed_loop_decay >= 0.1,
        "decay {}",
        d.extended_closed_loop_decay
    );
    assert!((d.extended_closed_loop_decay - 0.8).abs() < 1e-6);
    let p1 = d.property1.expect("𝔄_c Hurwitz gives Property 1");
    assert!(
        p1.output_residual < 1e-9,
        "H1 X_M − F_p = {}",
        p1.output_residual
    );
    assert!(p1.internal_model_residual < 1e-9);
    // The position x_pos tracks 10 F_p w (C_p = [0.1, 0]): row 1 of X_M is 10 F_p.
    let f = &d.plant.f;
    for j in 0..2 {
        assert!((p1.x_m[(0, j)] - 10.0 * f[(0, j)]).abs() < 1e-9);
    }
}

#[test]
fn example1_lmi_feasible_at_rate_2_gamma_0_1() {
    let m = model(EXAMPLE1);
    let d = design(&m).expect("design");
    let r = synthesize(&d, LAMBDA_2, GAMMA_0_1, m.margin).expect("runs");
    assert!(r.feasible, "{:?}", r.certificate);
    assert!(r.verified);
    let exact = r.ms_decay_rate.expect("exact rate of a feasible design");
    assert!(exact >= 0.1, "exact mean-square rate {exact} below γ");
    assert!(r.mean_square_stable == Some(true));
}

#[test]
fn example2_lmi_feasible_at_rate_4_5_gamma_0_1() {
    let m = model(EXAMPLE2);
    let d = design(&m).expect("design");
    let r = synthesize(&d, SamplingRate(4.5), GAMMA_0_1, m.margin).expect("runs");
    assert!(r.feasible, "{:?}", r.certificate);
    assert!(r.ms_decay_rate.expect("exact") >= 0.1);
    assert!(r.verified);
}

#[test]
fn example1_min_rate_increases_with_decay_rate_and_stays_above_the_bound() {
    let m = model(EXAMPLE1);
    let d = design(&m).expect("design");
    let cancel = CancelToken::new();
    let mut last = 0.0;
    for gamma in [0.02, 0.06, 0.1, 0.14] {
        let r = min_rate(&d, DecayRate(gamma), m.margin, &cancel).expect("runs");
        let lam = r.sampling_rate_min.expect("reachable");
        assert!(lam > last, "λ_min({gamma}) = {lam} not above {last}");
        assert!(
            lam >= r.necessary_sampling_rate,
            "below the bound that holds for every design"
        );
        assert!(
            r.design.ms_decay_rate.expect("exact") >= gamma,
            "design at λ_min verified"
        );
        last = lam;
        if gamma == 0.1 {
            // The paper: γ ≥ 0.1 needs λ ≥ 2 (its SDPT3 run); our certified value is at most 2.
            assert!(lam <= 2.0, "λ_min(0.1) = {lam}");
        }
    }
}

#[test]
fn example1_max_decay_at_rate_2_reaches_0_1() {
    let m = model(EXAMPLE1);
    let d = design(&m).expect("design");
    let r = max_decay(&d, LAMBDA_2, m.margin, &CancelToken::new(), &mut |_| {}).expect("runs");
    let g = r.decay_rate_max.expect("feasible");
    assert!(g >= 0.1 && g < r.necessary_decay_rate, "γ_max = {g}");
    assert!(r.design.ms_decay_rate.expect("exact") >= g);
    assert!(
        r.steps
            .iter()
            .filter(|s| s.certified)
            .all(|s| s.decay_rate <= g)
    );
}

#[test]
fn example1_published_design_is_mean_square_stable_at_rate_2() {
    let (m, d) = prepared(EXAMPLE1_PUBLISHED);
    let (q, w) = m.observer.clone().expect("published Q, W");
    let r = exact_rates(&d, &q, &w, LAMBDA_2).expect("rates");
    assert!(r.mean_square_stable);
    // Measured: 0.1304 > γ = 0.1, as the paper claims.
    assert!(
        r.ms_decay_rate > 0.1 && r.ms_decay_rate < 0.14,
        "{}",
        r.ms_decay_rate
    );
}

/// A finding, not a claim of the paper: with the printed regulator of Example 2, the printed
/// (Q, W) leave 𝔄 − Q H2 with an eigenvalue near +39 and the error system unstable in mean and
/// mean square at λ = 4.5 (and for every larger λ). Our synthesized design is fine.
#[test]
fn example2_published_design_is_not_mean_square_stable() {
    let (m, d) = prepared(EXAMPLE2_PUBLISHED);
    let (q, w) = m.observer.clone().expect("published Q, W");
    let r = exact_rates(&d, &q, &w, SamplingRate(4.5)).expect("rates");
    assert!(!r.mean_square_stable);
    assert!(r.ms_decay_rate < -2.0 && r.mean_decay_rate < -1.0, "{r:?}");
    assert!(spectral_abscissa(&(&d.extended - &q * &d.h2)).expect("eig") > 30.0);
}

#[test]
fn lmi_23_equals_the_generator_of_the_quadratic_lyapunov_function() {
    let m = model(EXAMPLE1);
    let d = design(&m).expect("design");
    let lmi = ObserverLmi::new(&d);
    let attempt = lmi.solve(LAMBDA_2, GAMMA_0_1, m.margin).expect("runs");
    let u = attempt.unknowns.expect("point");
    let (q, w) = attempt.observer.expect("observer");
    let mm = error_flow(&d, &q, &w);
    let p = block_diag(&[&u.p1, &u.p2]);
    let nn = jump_reset(d.n, 1);
    let generator =
        &p * &mm + mm.transpose() * &p + &p * 0.1 + (nn.transpose() * &p * &nn - &p) * 2.0;
    let direct = observer_lmi_matrix(&d.extended, &d.h2, &u, LAMBDA_2, GAMMA_0_1);
    let scale = direct.amax();
    assert!((generator - direct).amax() < 1e-9 * scale);
}

#[test]
fn full_loop_rate_formula_matches_the_brute_force_second_moment_operator() {
    let m = model(EXAMPLE1_PUBLISHED);
    let d = design(&m).expect("design");
    let (q, w) = m.observer.clone().expect("observer");
    let mm = error_flow(&d, &q, &w);
    let (flow, jump) = full_error_system(&d, &mm);
    for rate in [SamplingRate(2.0), SamplingRate(5.0)] {
        let brute = -spectral_abscissa(&second_moment_generator(&flow, &jump, rate)).expect("eig");
        let formula = exact_rates(&d, &q, &w, rate)
            .expect("rates")
            .full_loop_ms_decay_rate;
        assert!(
            (brute - formula).abs() < 1e-7,
            "λ = {rate}: brute {brute}, block formula {formula}"
        );
    }
}

#[test]
fn exact_second_moment_decays_at_the_exact_rate() {
    let m = model(EXAMPLE1_PUBLISHED);
    let d = design(&m).expect("design");
    let (q, w) = m.observer.clone().expect("observer");
    let mm = error_flow(&d, &q, &w);
    let rate = exact_rates(&d, &q, &w, LAMBDA_2)
        .expect("rates")
        .ms_decay_rate;
    let chi0 = nalgebra::DVector::from_fn(d.n + 1, |i, _| 1.0 / (1.0 + i as f64));
    let traj = second_moment_trajectory(&mm, &jump_reset(d.n, 1), LAMBDA_2, &chi0, 0.5, 400)
        .expect("trajectory");
    // Over [100, 200] s the dominant mode rules: the log-slope equals −rate.
    let slope = (traj[400] / traj[200]).ln() / 100.0;
    assert!((slope + rate).abs() < 2e-3, "slope {slope} vs rate {rate}");
}

#[test]
fn automatic_design_of_example1_places_both_decays_and_synthesizes() {
    let mut m = model(EXAMPLE1);
    m.internal_model = None;
    m.stabilizer = None;
    let d = design(&m).expect("automatic design");
    assert_eq!(
        d.internal_model.k,
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0])
    );
    assert_eq!(
        d.internal_model.g1,
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0])
    );
    assert!(d.stabilizer.control_decay > m.design.control_decay);
    assert!(d.stabilizer.estimation_decay > m.design.estimation_decay);
    // Separation: σ(𝔄_c) = σ(A + B C_ζ) ∪ σ(A − B_ζ C).
    let want = d
        .stabilizer
        .control_decay
        .min(d.stabilizer.estimation_decay);
    assert!((d.extended_closed_loop_decay - want).abs() < 1e-6);
    assert!(d.property1.as_ref().expect("Hurwitz").output_residual < 1e-9);
    let r = synthesize(&d, SamplingRate(3.0), GAMMA_0_1, m.margin).expect("runs");
    assert!(r.feasible && r.verified);
}

/// A two-input, two-output plant tracking a constant and a sinusoid per channel.
pub const TWO_OUTPUT: &str = r#"{
  "plant": {
    "A": [[-1, 1, 0], [0, 0.5, 1], [0, 0, -2]],
    "B": [[0, 0], [1, 0], [0, 1]],
    "E": [[0, 0, 0], [0, 0, 0], [0, 0, 0]],
    "C": [[1, 0, 0], [0, 0, 1]],
    "F": [[1, 0, 0], [0, 1, 0]]
  },
  "exosystem": { "S": [[0, 1, 0], [-1, 0, 0], [0, 0, 0]] },
  "sampling": { "rate": 6 },
  "design": { "control_decay": 0.3, "estimation_decay": 0.5 }
}"#;

#[test]
fn automatic_design_works_for_two_inputs_and_two_outputs() {
    let m = model(TWO_OUTPUT);
    let d = design(&m).expect("automatic design for m = p = 2");
    // Minimal polynomial s (s² + 1): three states per channel.
    assert_eq!(d.internal_model_states(), 6);
    assert!(d.extended_closed_loop_decay > 0.3 - 1e-9);
    assert!(d.property1.as_ref().expect("Hurwitz").output_residual < 1e-8);
    let r = min_rate(&d, DecayRate(0.05), m.margin, &CancelToken::new()).expect("runs");
    assert_eq!(
        r.method,
        MinRateMethod::Infimum,
        "p = 2: from LMI (23)'s refuted infimum, one probe"
    );
    let lam = r.sampling_rate_min.expect("reachable");
    assert!(
        lam >= r.sampling_rate_lower_bound
            && r.sampling_rate_lower_bound >= r.necessary_sampling_rate
    );
    assert!(r.design.verified, "{:?}", r.design.ms_decay_rate);
}

/// The certificate of a synthesized design, rebuilt independently of the solver's assembly:
/// from the reported P1, P2, Q, W, the generator form He(P M) + γ P + λ (Nᵀ P N − P) of
/// LMI (23) (docs/math.md §6) has the reported largest eigenvalue, below −ε/2, and
/// P = diag(P1, P2) has the reported extreme eigenvalues, at least 1/2.
#[test]
fn certificate_is_the_eigenvalue_check_of_lmi_23_rebuilt_from_p_q_w() {
    for (text, rate) in [(EXAMPLE1, 2.0), (EXAMPLE2, 4.5)] {
        let m = model(text);
        let d = design(&m).expect("design");
        let r = synthesize(&d, SamplingRate(rate), GAMMA_0_1, m.margin).expect("runs");
        assert!(r.feasible, "{text}");
        let c = r.certificate.as_ref().expect("certificate");
        let matrix = |rows: &Option<Vec<Vec<f64>>>| {
            sporadic_core::scenario::matrix_of(rows.as_ref().expect("reported"))
        };
        let (p1, p2, q, w) = (matrix(&r.p1), matrix(&r.p2), matrix(&r.q), matrix(&r.w));
        let p = block_diag(&[&p1, &p2]);
        let mm = error_flow(&d, &q, &w);
        let nn = jump_reset(d.n, 1);
        let generator =
            &p * &mm + mm.transpose() * &p + &p * 0.1 + (nn.transpose() * &p * &nn - &p) * rate;
        let lmi_max = *symmetric_eigenvalues(&generator)
            .expect("eig")
            .last()
            .expect("n + p");
        let scale = generator.amax();
        assert!(
            (lmi_max - c.lmi_max_eigenvalue).abs() <= 1e-8 * scale,
            "rebuilt max eig {lmi_max}, reported {}",
            c.lmi_max_eigenvalue
        );
        assert!(
            lmi_max <= -0.5 * m.margin,
            "the LMI holds with half its margin"
        );
        let p_eigs = symmetric_eigenvalues(&p).expect("eig");
        let (lo, hi) = (p_eigs[0], *p_eigs.last().expect("n + p"));
        assert!((lo - c.p_min_eigenvalue).abs() <= 1e-9 * hi);
        assert!((hi - c.p_max_eigenvalue).abs() <= 1e-9 * hi);
        assert!(
            lo >= 0.5 && (c.condition_number.expect("P ≻ 0") - hi / lo).abs() <= 1e-9 * hi / lo
        );
    }
}

/// Can the rounding of the printed digits explain that the printed Example 2 design is not
/// mean-square stable (docs/math.md §9, §10)? Every non-integer printed entry of B_ζ, C_ζ, Q
/// and W is moved within half a unit of its last printed digit (A_ζ rebuilt from them by the
/// construction it follows, integers kept: they are structural), at random and at the corners
/// of the box, and the exact mean-square rate at λ = 4.5 is recomputed. Measured: the rate
/// stays near −2.81 everywhere in the box, so rounding cannot explain it.
#[test]
fn example2_printed_design_stays_unstable_under_every_rounding_of_its_digits() {
    let text = EXAMPLE2_PUBLISHED;
    let v: serde_json::Value = serde_json::from_str(text).expect("preset");
    // Half a unit of the last printed digit of each number, from the preset's text.
    let half_unit = |x: &serde_json::Value| -> f64 {
        let s = x.to_string();
        match s.split_once('.') {
            Some((_, decimals)) => 0.5 * 10f64.powi(-(decimals.len() as i32)),
            None => 0.0,
        }
    };
    let (m0, _) = prepared(text);
    let mut rng_state: u64 = 0x2E_5A_1B;
    let mut uniform = || {
        rng_state = rng_state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng_state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let entries = |key: &str, name: &str| -> Vec<(f64, f64)> {
        v[key][name]
            .as_array()
            .expect("rows")
            .iter()
            .flat_map(|row| row.as_array().expect("row").clone())
            .map(|x| (x.as_f64().expect("number"), half_unit(&x)))
            .collect()
    };
    let groups = [
        entries("stabilizer", "B"),
        entries("stabilizer", "C"),
        entries("observer", "Q"),
        entries("observer", "W"),
    ];
    let dims = [(4, 1), (1, 4), (8, 1), (1, 1)];
    let mut worst = f64::INFINITY;
    let mut best = f64::NEG_INFINITY;
    for sample in 0..400 {
        // Half of the samples at corners of the box (each entry at ±half a unit).
        let corner = sample % 2 == 0;
        let moved: Vec<DMatrix<f64>> = groups
            .iter()
            .zip(dims)
            .map(|(g, (r, c))| {
                let vals: Vec<f64> = g
                    .iter()
                    .map(|(x, h)| {
                        let u = uniform();
                        x + h * if corner { u.signum() } else { u }
                    })
                    .collect();
                DMatrix::from_row_slice(r, c, &vals)
            })
            .collect();
        let mut m = m0.clone();
        let (g1, g2, k) = m.internal_model.clone().expect("printed");
        let d_zeta = m.stabilizer.as_ref().expect("printed").3.clone();
        let a_zeta = stabilizer_state_matrix(&m.plant, &g1, &g2, &k, &moved[0], &moved[1], &d_zeta);
        m.stabilizer = Some((a_zeta, moved[0].clone(), moved[1].clone(), d_zeta));
        let d = design(&m).expect("design");
        let r = exact_rates(&d, &moved[2], &moved[3], SamplingRate(4.5)).expect("rates");
        worst = worst.min(r.ms_decay_rate);
        best = best.max(r.ms_decay_rate);
    }
    eprintln!(
        "printed Example 2 design, 400 roundings of its digits: exact mean-square rate in [{worst:.4}, {best:.4}]"
    );
    assert!(
        best < -2.5,
        "a rounding of the printed digits is stable: {best}"
    );
}
