//! Eigenvalues of the matrices control theory is made of, where nalgebra's Schur iteration
//! gave up: nilpotent chains of integrators, Jordan blocks up to size 12, companion matrices,
//! derogatory matrices and entries spanning 1e±8. Each is built with known eigenvalues and
//! checked to the accuracy a backward-stable method gives, about ε^{1/k}·‖A‖ for a Jordan
//! block of size k.

mod common;

use nalgebra::DMatrix;
use sporadic_core::linalg::eigenvalues;

/// A fixed orthogonal matrix (a product of Householder reflections from a deterministic
/// sequence), to hide the structure of a test matrix without changing its eigenvalues.
fn orthogonal(n: usize, seed: u64) -> DMatrix<f64> {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut q = DMatrix::<f64>::identity(n, n);
    for _ in 0..3 {
        let v = nalgebra::DVector::from_fn(n, |_, _| next());
        let h = DMatrix::<f64>::identity(n, n) - &v * v.transpose() * (2.0 / v.norm_squared());
        q = &q * h;
    }
    q
}

/// Every computed eigenvalue lies within `tol` of some wanted one, and the counts match.
fn assert_eigenvalues(what: &str, got: &[(f64, f64)], want: &[(f64, f64)], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: count");
    for &(re, im) in got {
        let d = want
            .iter()
            .map(|&(wr, wi)| ((re - wr).powi(2) + (im - wi).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d <= tol,
            "{what}: {re}{im:+}i is {d:.2e} from every wanted eigenvalue (tol {tol:.1e})"
        );
    }
    // And every wanted one is matched (same multiset up to tol, by the sums).
    let sum = |v: &[(f64, f64)]| v.iter().map(|e| e.0).sum::<f64>();
    assert!(
        (sum(got) - sum(want)).abs() <= tol * want.len() as f64,
        "{what}: trace"
    );
}

fn jordan(n: usize, mu: f64) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            mu
        } else if j == i + 1 {
            1.0
        } else {
            0.0
        }
    })
}

/// ε^{1/k}·‖A‖ with a safety factor: the backward-stable accuracy of a k × k Jordan block.
fn jordan_tolerance(k: usize, norm: f64) -> f64 {
    8.0 * f64::EPSILON.powf(1.0 / k as f64) * (1.0 + norm)
}

#[test]
fn chains_of_integrators_are_nilpotent_to_backward_stable_accuracy() {
    for k in 1..=12 {
        let a = jordan(k, 0.0);
        let e = eigenvalues(&a).expect("converges");
        assert_eigenvalues(
            &format!("integrator chain {k}"),
            &e,
            &vec![(0.0, 0.0); k],
            jordan_tolerance(k, 1.0),
        );
    }
}

#[test]
fn the_triple_integrator_of_the_hardening_report_converges() {
    // A = the 3 × 3 shift: nalgebra's Schur iteration stopped on it.
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let e = eigenvalues(&a).expect("converges");
    assert_eigenvalues("triple integrator", &e, &[(0.0, 0.0); 3], 1e-5);
}

#[test]
fn jordan_blocks_up_to_size_12_hidden_by_an_orthogonal_similarity() {
    for k in 1..=12 {
        for mu in [0.0, 1.0, -2.5] {
            let q = orthogonal(k, k as u64 * 31 + 7);
            let a = &q * jordan(k, mu) * q.transpose();
            let e = eigenvalues(&a).expect("converges");
            let norm = a.norm();
            assert_eigenvalues(
                &format!("J_{k}({mu})"),
                &e,
                &vec![(mu, 0.0); k],
                jordan_tolerance(k, norm),
            );
        }
    }
}

#[test]
fn complex_jordan_blocks_of_a_repeated_harmonic() {
    // The real Jordan form of ±2i with blocks of size k (a resonant exosystem of order 2k).
    for k in 1..=5 {
        let n = 2 * k;
        let mut a = DMatrix::zeros(n, n);
        for b in 0..k {
            let i = 2 * b;
            a[(i, i + 1)] = 2.0;
            a[(i + 1, i)] = -2.0;
            if b + 1 < k {
                a[(i, i + 2)] = 1.0;
                a[(i + 1, i + 3)] = 1.0;
            }
        }
        let q = orthogonal(n, 99 + k as u64);
        let a = &q * a * q.transpose();
        let e = eigenvalues(&a).expect("converges");
        let mut want = vec![(0.0, 2.0); k];
        want.extend(vec![(0.0, -2.0); k]);
        assert_eigenvalues(
            &format!("harmonic Jordan block of size {k}"),
            &e,
            &want,
            jordan_tolerance(k, a.norm()),
        );
    }
}

#[test]
fn companion_matrices_have_their_polynomials_roots() {
    // Roots given, polynomial formed, companion built, roots recovered.
    let cases: Vec<Vec<(f64, f64)>> = vec![
        vec![(-1.0, 0.0), (-2.0, 0.0), (-3.0, 0.0)],
        vec![(0.0, 1.0), (0.0, -1.0), (0.0, 0.0)],
        vec![
            (0.5, 2.0),
            (0.5, -2.0),
            (-4.0, 0.0),
            (1.0, 0.0),
            (-0.25, 0.0),
        ],
        vec![(0.0, 0.0); 6],
        vec![(-1.0, 0.0); 4],
    ];
    for roots in cases {
        // Coefficients of Π (s − r), low order first, leading 1.
        let mut poly = vec![nalgebra::Complex::new(1.0, 0.0)];
        for &(re, im) in &roots {
            let r = nalgebra::Complex::new(re, im);
            let mut next = vec![nalgebra::Complex::new(0.0, 0.0); poly.len() + 1];
            for (i, c) in poly.iter().enumerate() {
                next[i + 1] += c;
                next[i] -= c * r;
            }
            poly = next;
        }
        let n = roots.len();
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i + 1 == j {
                1.0
            } else if i == n - 1 {
                -poly[j].re
            } else {
                0.0
            }
        });
        let e = eigenvalues(&a).expect("converges");
        // A root of multiplicity m is accurate to ε^{1/m}.
        let mult = roots
            .iter()
            .map(|r| roots.iter().filter(|s| *s == r).count())
            .max()
            .unwrap_or(1);
        assert_eigenvalues(
            &format!("companion of {roots:?}"),
            &e,
            &roots,
            jordan_tolerance(mult, a.norm()) * 10.0,
        );
    }
}

#[test]
fn badly_scaled_entries_of_1e_plus_minus_8_are_balanced_away() {
    // D J D⁻¹ with D spanning 1e±8: the same eigenvalues, entries from 1e-16 to 1e16 apart.
    let base = DMatrix::from_row_slice(
        4,
        4,
        &[
            -1.0, 2.0, 0.7, 0.5, //
            0.0, -3.0, 1.0, 0.0, //
            0.3, 0.0, -0.5, 2.0, //
            0.0, 0.0, -2.0, -0.5,
        ],
    );
    let want = eigenvalues(&base).expect("converges");
    let d = [1e8, 1.0, 1e-8, 1e4];
    let a = DMatrix::from_fn(4, 4, |i, j| base[(i, j)] * d[i] / d[j]);
    assert!(a.amax() > 1e15 && a.iter().any(|v| *v != 0.0 && v.abs() < 1e-16));
    let got = eigenvalues(&a).expect("converges");
    assert_eigenvalues("diagonally scaled", &got, &want, 1e-9);
}

#[test]
fn derogatory_and_trivial_matrices() {
    let rot = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    let two = sporadic_core::linalg::block_diag(&[&rot, &rot]);
    let q = orthogonal(4, 5);
    let a = &q * two * q.transpose();
    let e = eigenvalues(&a).expect("converges");
    assert_eigenvalues(
        "two equal rotations",
        &e,
        &[(0.0, 1.0), (0.0, -1.0), (0.0, 1.0), (0.0, -1.0)],
        1e-7,
    );
    for n in [1, 3, 8] {
        let zero = eigenvalues(&DMatrix::zeros(n, n)).expect("zero");
        assert_eigenvalues("zero", &zero, &vec![(0.0, 0.0); n], 0.0);
        let eye = eigenvalues(&(DMatrix::<f64>::identity(n, n) * 3.0)).expect("identity");
        assert_eigenvalues("3 I", &eye, &vec![(3.0, 0.0); n], 1e-14);
    }
    assert!(
        eigenvalues(&DMatrix::zeros(0, 0))
            .expect("empty")
            .is_empty()
    );
}

#[test]
fn random_matrices_agree_with_their_trace_and_determinant() {
    for (n, seed) in [(5, 1), (9, 2), (16, 3), (30, 4)] {
        let q = orthogonal(n, seed);
        let a = DMatrix::from_fn(n, n, |i, j| {
            q[(i, j)] * 3.0 + if i == j { -1.0 } else { 0.0 }
        });
        let e = eigenvalues(&a).expect("converges");
        let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
        assert!((trace - e.iter().map(|x| x.0).sum::<f64>()).abs() < 1e-10 * n as f64);
        // det = Π λ (complex product).
        let prod = e
            .iter()
            .fold(nalgebra::Complex::new(1.0, 0.0), |p, &(re, im)| {
                p * nalgebra::Complex::new(re, im)
            });
        let det = a.clone().lu().determinant();
        assert!(
            (prod.re - det).abs() <= 1e-9 * (1.0 + det.abs())
                && prod.im.abs() < 1e-9 * (1.0 + det.abs()),
            "n = {n}: Π λ = {prod}, det = {det}"
        );
    }
}
