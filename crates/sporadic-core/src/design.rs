//! The regulator around the hybrid observer (docs/math.md §2–4): the internal model (G1, G2, K),
//! the stabilizer (A_ζ, B_ζ, C_ζ, D_ζ) by eigenvalue placement on the cascade, and the
//! extended matrices 𝔄, 𝔅_c, H2, 𝔄_c with Property 1. (The closed-loop flow F_cl of §8 in
//! the original coordinates is built from these in `closed_loop.rs`.)
//!
//! Automatic design. The internal model has one copy of the exosystem's minimal polynomial
//! per error channel, in controllable companion form (so (G1, G2) is controllable), and K
//! reads the first state of each copy (K = [1 0] for the paper's examples), or another K
//! from a fixed list when that one leaves the cascade undetectable. The stabilizer is the
//! observer-based controller of docs/math.md §4 with both gains from a *shifted LQR*: C_ζ = −K_c
//! with K_c from the Riccati equation of (A + β_c I, B) and B_ζ = L from the dual equation of
//! (A + β_o I, Cᵀ), weights Q = I, R = I. A shifted LQR guarantees decay > β_c for A + B C_ζ
//! and > β_o for A − B_ζ C, for any m and p, and by separation σ(𝔄_c) is their union.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::assumptions::{exosystem_modes, format_eigenvalue, pbh_failure};
use crate::error::{CoreError, Result};
use crate::linalg::{block, block_diag, care, eigenvalues, solve_sylvester, spectral_abscissa};
use crate::rates::SamplingRate;
use crate::scenario::{Dimensions, Model, Plant, Rows, check_closed_loop_size, rows_of};

/// (G1, G2, K) with where it came from.
#[derive(Clone, Debug)]
pub struct InternalModel {
    /// G1 (n_z × n_z)
    pub g1: DMatrix<f64>,
    /// G2 (n_z × p)
    pub g2: DMatrix<f64>,
    /// K (m × n_z)
    pub k: DMatrix<f64>,
    pub automatic: bool,
    /// Monic minimal polynomial of S, coefficients a_0 … a_{d−1} of s^d + a_{d−1}s^{d−1} + … + a_0.
    pub minimal_polynomial: Vec<f64>,
}

/// (A_ζ, B_ζ, C_ζ, D_ζ) with where it came from.
#[derive(Clone, Debug)]
pub struct Stabilizer {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub automatic: bool,
    /// −max Re eig(A + B C_ζ) of the cascade (docs/math.md §4).
    pub control_decay: f64,
    /// −max Re eig(A − B_ζ C) of the cascade.
    pub estimation_decay: f64,
}

/// Property 1: (X_M, Z) with X_M S = A_cl X_M + B_cl Z + E_cl, H1 X_M = F_p, Z S = G1 Z.
#[derive(Clone, Debug)]
pub struct Property1 {
    /// X_M ((n_p + n_ζ) × q)
    pub x_m: DMatrix<f64>,
    /// Z (n_z × q)
    pub z: DMatrix<f64>,
    /// max |H1 X_M − F_p|: zero is the internal-model principle at work.
    pub output_residual: f64,
    /// max |Z S − G1 Z|.
    pub internal_model_residual: f64,
}

/// Everything the synthesis, the verification and the simulation need about the regulator.
#[derive(Clone, Debug)]
pub struct Design {
    pub dims: Dimensions,
    pub plant: Plant,
    /// S
    pub exosystem: DMatrix<f64>,
    pub internal_model: InternalModel,
    pub stabilizer: Stabilizer,
    /// n = n_p + n_ζ + n_z
    pub n: usize,
    /// A_cl = [[A_p, B_p C_ζ], [0, A_ζ]]
    pub a_cl: DMatrix<f64>,
    /// B_cl = [[B_p D_ζ], [B_ζ]] K
    pub b_cl: DMatrix<f64>,
    /// E_cl = [[E_p], [0]]
    pub e_cl: DMatrix<f64>,
    /// H1 = [C_p, 0]
    pub h1: DMatrix<f64>,
    /// 𝔄 = [[A_cl, B_cl], [0, G1]]
    pub extended: DMatrix<f64>,
    /// 𝔅_c = [[0], [G2]]
    pub injection: DMatrix<f64>,
    /// H2 = [H1, 0]
    pub h2: DMatrix<f64>,
    /// 𝔄_c = 𝔄 + 𝔅_c H2, must be Hurwitz
    pub extended_closed_loop: DMatrix<f64>,
    /// −max Re eig 𝔄_c (β; > 0 iff Hurwitz)
    pub extended_closed_loop_decay: f64,
    /// The eigenvalue of 𝔄_c with the largest real part (re, im ≥ 0).
    pub extended_closed_loop_rightmost: (f64, f64),
    /// max Re eig 𝔄: every observer of this structure needs λ ≥ γ + 2 · this (docs/math.md §7).
    pub extended_abscissa: f64,
    /// Present when 𝔄_c is Hurwitz (then the Sylvester equation has a unique solution).
    pub property1: Option<Property1>,
}

impl Design {
    /// n_ζ
    pub fn stabilizer_states(&self) -> usize {
        self.stabilizer.a.nrows()
    }

    /// n_z
    pub fn internal_model_states(&self) -> usize {
        self.internal_model.g1.nrows()
    }

    /// λ − 2 max Re eig 𝔄: no (Q, W) of this structure has a larger mean-square rate at λ
    /// (docs/math.md §7).
    pub fn best_possible_ms_decay_rate(&self, rate: SamplingRate) -> f64 {
        rate.get() - 2.0 * self.extended_abscissa
    }

    /// When 𝔄_c is not Hurwitz (a given stabilizer that does not stabilize the cascade): a
    /// sentence naming its rightmost eigenvalue, for verdicts. Such a design is a result to
    /// report, not an error.
    pub fn instability(&self) -> Option<String> {
        (self.extended_closed_loop_decay <= 0.0).then(|| {
            format!(
                "the extended closed loop 𝔄_c is not Hurwitz (rightmost eigenvalue s = {}): the stabilizer does not stabilize the cascade, so no observer makes the loop mean-square stable",
                format_eigenvalue(
                    self.extended_closed_loop_rightmost.0,
                    self.extended_closed_loop_rightmost.1
                )
            )
        })
    }

    /// Checks a given observer's shapes now that n is known.
    pub fn check_observer(&self, q: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<()> {
        let p = self.dims.outputs;
        if q.shape() != (self.n, p) {
            return Err(CoreError::Shape {
                field: "observer.Q".into(),
                expected: format!(
                    "{}×{p} (n × p, n = n_p + n_ζ + n_z = {} + {} + {})",
                    self.n,
                    self.dims.plant_states,
                    self.stabilizer_states(),
                    self.internal_model_states()
                ),
                got: format!("{}×{}", q.nrows(), q.ncols()),
            });
        }
        if w.shape() != (p, p) {
            return Err(CoreError::Shape {
                field: "observer.W".into(),
                expected: format!("{p}×{p} (p × p)"),
                got: format!("{}×{}", w.nrows(), w.ncols()),
            });
        }
        Ok(())
    }
}

/// Monic minimal polynomial of S from its eigenvalues and Jordan indices (real coefficients,
/// low order first, leading 1 omitted).
pub(crate) fn minimal_polynomial(s: &DMatrix<f64>) -> Result<Vec<f64>> {
    let modes = exosystem_modes(s)?;
    // Coefficients low order first, including the leading 1.
    let mut poly = vec![1.0];
    let mul = |p: &[f64], f: &[f64]| {
        let mut out = vec![0.0; p.len() + f.len() - 1];
        for (i, a) in p.iter().enumerate() {
            for (j, b) in f.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        out
    };
    for &(re, im, k) in &modes.modes {
        let factor: Vec<f64> = if im.abs() < 1e-12 {
            vec![-re, 1.0]
        } else {
            vec![re * re + im * im, -2.0 * re, 1.0]
        };
        for _ in 0..k {
            poly = mul(&poly, &factor);
        }
    }
    poly.pop();
    Ok(poly
        .into_iter()
        .map(|c| if c.abs() < 1e-12 { 0.0 } else { c })
        .collect())
}

/// Controllable companion form of s^d + a_{d−1}s^{d−1} + … + a_0: ones on the
/// superdiagonal, −a in the last row; the input enters the last state.
pub(crate) fn companion(coeffs: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let d = coeffs.len();
    let mut g1 = DMatrix::zeros(d, d);
    for i in 0..d.saturating_sub(1) {
        g1[(i, i + 1)] = 1.0;
    }
    for (j, a) in coeffs.iter().enumerate() {
        g1[(d - 1, j)] = -a;
    }
    let mut g2 = DMatrix::zeros(d, 1);
    if d > 0 {
        g2[(d - 1, 0)] = 1.0;
    }
    (g1, g2)
}

/// The cascade of docs/math.md §4 that the stabilizer must stabilize:
/// A = [[A_p, B_p D_ζ K], [G2 C_p, G1]], B = [[B_p], [0]], C = [0, K].
pub(crate) fn cascade(
    plant: &Plant,
    g1: &DMatrix<f64>,
    g2: &DMatrix<f64>,
    k: &DMatrix<f64>,
    d_zeta: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let a = block(&[
        &[Some(&plant.a), Some(&(&plant.b * d_zeta * k))],
        &[Some(&(g2 * &plant.c)), Some(g1)],
    ]);
    let nz = g1.nrows();
    let b = block(&[
        &[Some(&plant.b)],
        &[Some(&DMatrix::zeros(nz, plant.b.ncols()))],
    ]);
    let c = block(&[&[Some(&DMatrix::zeros(k.nrows(), plant.a.nrows())), Some(k)]]);
    (a, b, c)
}

/// A_ζ = A + B C_ζ − B_ζ C: the observer-based stabilizer built from its two gains.
pub fn stabilizer_state_matrix(
    plant: &Plant,
    g1: &DMatrix<f64>,
    g2: &DMatrix<f64>,
    k: &DMatrix<f64>,
    b_zeta: &DMatrix<f64>,
    c_zeta: &DMatrix<f64>,
    d_zeta: &DMatrix<f64>,
) -> DMatrix<f64> {
    let (a, b, c) = cascade(plant, g1, g2, k, d_zeta);
    a + b * c_zeta - b_zeta * c
}

/// Candidate K matrices: first the selector of the first state of each copy, then a fixed
/// pseudo-random list (deterministic, so designs are reproducible).
fn k_candidates(m: usize, p: usize, d: usize) -> Vec<DMatrix<f64>> {
    let nz = p * d;
    let mut out = Vec::new();
    let mut selector = DMatrix::zeros(m, nz);
    for i in 0..m.min(p) {
        selector[(i, i * d)] = 1.0;
    }
    out.push(selector);
    let mut state: u64 = 0x005E_ED0F_5A4D;
    for _ in 0..12 {
        out.push(DMatrix::from_fn(m, nz, |_, _| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) as f64 / (1u64 << 31) as f64) * 2.0 - 1.0
        }));
    }
    out
}

/// Builds (or takes) the internal model and stabilizer, then the extended matrices.
pub fn design(model: &Model) -> Result<Design> {
    let Dimensions {
        plant_states: np,
        inputs: m,
        outputs: p,
        ..
    } = model.dims;
    let plant = &model.plant;
    let given_stabilizer = model.stabilizer.clone();
    let feedthrough = match &given_stabilizer {
        Some((.., d)) => d.clone(),
        None => model.design.feedthrough.clone(),
    };
    let minimal_polynomial = minimal_polynomial(&model.exosystem)?;
    let internal_model = match &model.internal_model {
        Some((g1, g2, k)) => InternalModel {
            g1: g1.clone(),
            g2: g2.clone(),
            k: k.clone(),
            automatic: false,
            minimal_polynomial: minimal_polynomial.clone(),
        },
        None => {
            let (cg1, cg2) = companion(&minimal_polynomial);
            let copies_g1: Vec<&DMatrix<f64>> = (0..p).map(|_| &cg1).collect();
            let copies_g2: Vec<&DMatrix<f64>> = (0..p).map(|_| &cg2).collect();
            let g1 = block_diag(&copies_g1);
            let g2 = block_diag(&copies_g2);
            let d = minimal_polynomial.len();
            check_closed_loop_size(2 * (np + p * d))?;
            let (beta_c, beta_o) = (model.design.control_decay, model.design.estimation_decay);
            let k = k_candidates(m, p, d)
                .into_iter()
                .find(|k| {
                    let (a, b, c) = cascade(plant, &g1, &g2, k, &feedthrough);
                    matches!(pbh_failure(&a, &b, beta_c), Ok(None))
                        && matches!(pbh_failure(&a.transpose(), &c.transpose(), beta_o), Ok(None))
                })
                .ok_or_else(|| {
                    CoreError::Design(format!(
                        "no internal-model output matrix K makes the cascade stabilizable with decay {beta_c} and detectable with decay {beta_o}; lower design.control_decay / design.estimation_decay or give internal_model"
                    ))
                })?;
            InternalModel {
                g1,
                g2,
                k,
                automatic: true,
                minimal_polynomial,
            }
        }
    };
    let InternalModel { g1, g2, k, .. } = &internal_model;
    let (ca, cb, cc) = cascade(plant, g1, g2, k, &feedthrough);
    let stabilizer = match given_stabilizer {
        Some((a, b, c, d)) => {
            // docs/math.md §4's construction has n_ζ = n_p + n_z; a given stabilizer of another size
            // is accepted (the decays of the cascade are then not defined).
            let control_decay = if c.ncols() == ca.nrows() {
                -spectral_abscissa(&(&ca + &cb * &c))?
            } else {
                f64::NAN
            };
            let estimation_decay = if b.nrows() == ca.nrows() {
                -spectral_abscissa(&(&ca - &b * &cc))?
            } else {
                f64::NAN
            };
            Stabilizer {
                a,
                b,
                c,
                d,
                automatic: false,
                control_decay,
                estimation_decay,
            }
        }
        None => place_stabilizer(&ca, &cb, &cc, &feedthrough, model)?,
    };
    extended(model, internal_model, stabilizer)
}

fn place_stabilizer(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    model: &Model,
) -> Result<Stabilizer> {
    let (beta_c, beta_o) = (model.design.control_decay, model.design.estimation_decay);
    let nx = a.nrows();
    let eye = DMatrix::<f64>::identity(nx, nx);
    let shifted = a + &eye * beta_c;
    let ru = DMatrix::identity(b.ncols(), b.ncols());
    let x = care(&shifted, b, &eye, &ru).map_err(|e| {
        let mode = pbh_failure(a, b, beta_c).ok().flatten();
        CoreError::Design(match mode {
            Some((re, im)) => format!("control placement with decay {beta_c}: the cascade mode s = {} is not controllable", format_eigenvalue(re, im)),
            None => format!("control placement with decay {beta_c} failed: {e}"),
        })
    })?;
    let c_zeta = -(b.transpose() * &x);
    let shifted_t = a.transpose() + &eye * beta_o;
    let ry = DMatrix::identity(c.nrows(), c.nrows());
    let y = care(&shifted_t, &c.transpose(), &eye, &ry).map_err(|e| {
        let mode = pbh_failure(&a.transpose(), &c.transpose(), beta_o).ok().flatten();
        CoreError::Design(match mode {
            Some((re, im)) => format!("estimation placement with decay {beta_o}: the cascade mode s = {} is not observable from u_G = K z", format_eigenvalue(re, im)),
            None => format!("estimation placement with decay {beta_o} failed: {e}"),
        })
    })?;
    let b_zeta = &y * c.transpose();
    let a_zeta = a + b * &c_zeta - &b_zeta * c;
    Ok(Stabilizer {
        control_decay: -spectral_abscissa(&(a + b * &c_zeta))?,
        estimation_decay: -spectral_abscissa(&(a - &b_zeta * c))?,
        a: a_zeta,
        b: b_zeta,
        c: c_zeta,
        d: d.clone(),
        automatic: true,
    })
}

/// The extended matrices of docs/math.md §3 and Property 1.
fn extended(
    model: &Model,
    internal_model: InternalModel,
    stabilizer: Stabilizer,
) -> Result<Design> {
    let plant = &model.plant;
    let Dimensions {
        plant_states: np,
        outputs: p,
        exosystem_states: q,
        ..
    } = model.dims;
    let (g1, g2, k) = (&internal_model.g1, &internal_model.g2, &internal_model.k);
    let nzeta = stabilizer.a.nrows();
    let nz = g1.nrows();
    let n = np + nzeta + nz;
    check_closed_loop_size(n)?;
    let a_cl = block(&[
        &[Some(&plant.a), Some(&(&plant.b * &stabilizer.c))],
        &[None, Some(&stabilizer.a)],
    ]);
    let b_cl = block(&[&[Some(&(&plant.b * &stabilizer.d))], &[Some(&stabilizer.b)]]) * k;
    let e_cl = block(&[&[Some(&plant.e)], &[Some(&DMatrix::zeros(nzeta, q))]]);
    let h1 = block(&[&[Some(&plant.c), Some(&DMatrix::zeros(p, nzeta))]]);
    let extended = block(&[&[Some(&a_cl), Some(&b_cl)], &[None, Some(g1)]]);
    let injection = block(&[&[Some(&DMatrix::zeros(np + nzeta, p))], &[Some(g2)]]);
    let h2 = block(&[&[Some(&h1), Some(&DMatrix::zeros(p, nz))]]);
    let extended_closed_loop = &extended + &injection * &h2;
    let extended_closed_loop_rightmost = eigenvalues(&extended_closed_loop)?
        .into_iter()
        .map(|(re, im)| (re, im.abs()))
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |a, b| if b.0 > a.0 { b } else { a },
        );
    let extended_closed_loop_decay = -extended_closed_loop_rightmost.0;
    let extended_abscissa = spectral_abscissa(&extended)?;
    // Π S = 𝔄_c Π + [E_cl; −G2 F_p]  ⇔  (−𝔄_c) Π + Π S = [E_cl; −G2 F_p]: unique when
    // σ(𝔄_c) ∩ σ(S) = ∅, which a Hurwitz 𝔄_c guarantees; a given stabilizer that does not
    // stabilize usually still has it, and its error coordinates are then still defined.
    let rhs = block(&[&[Some(&e_cl)], &[Some(&-(g2 * &plant.f))]]);
    let property1 = solve_sylvester(&-&extended_closed_loop, &model.exosystem, &rhs)
        .ok()
        .map(|pi| {
            let x_m = pi.rows(0, np + nzeta).into_owned();
            let z = pi.rows(np + nzeta, nz).into_owned();
            Property1 {
                output_residual: (&h1 * &x_m - &plant.f).amax(),
                internal_model_residual: (&z * &model.exosystem - g1 * &z).amax(),
                x_m,
                z,
            }
        });
    Ok(Design {
        dims: model.dims,
        plant: plant.clone(),
        exosystem: model.exosystem.clone(),
        internal_model,
        stabilizer,
        n,
        a_cl,
        b_cl,
        e_cl,
        h1,
        extended,
        injection,
        h2,
        extended_closed_loop,
        extended_closed_loop_decay,
        extended_closed_loop_rightmost,
        extended_abscissa,
        property1,
    })
}

/// The regulator's matrices as JSON, for reports and exports.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DesignReport {
    pub internal_model: NamedMatrices,
    pub internal_model_automatic: bool,
    pub minimal_polynomial: Vec<f64>,
    pub stabilizer: NamedMatrices,
    pub stabilizer_automatic: bool,
    /// −max Re eig(A + B C_ζ) and −max Re eig(A − B_ζ C) of the cascade.
    pub control_decay: f64,
    pub estimation_decay: f64,
    pub extended: Rows,
    pub injection: Rows,
    pub h2: Rows,
    pub extended_closed_loop: Rows,
    pub extended_closed_loop_decay: f64,
    pub extended_abscissa: f64,
    pub property1: Option<Property1Report>,
}

/// Matrices by name (G1, G2, K or A, B, C, D), as rows.
pub type NamedMatrices = std::collections::BTreeMap<String, Rows>;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Property1Report {
    pub x_m: Rows,
    pub z: Rows,
    pub output_residual: f64,
    pub internal_model_residual: f64,
}

impl Design {
    pub fn report(&self) -> DesignReport {
        let named = |pairs: &[(&str, &DMatrix<f64>)]| -> NamedMatrices {
            pairs
                .iter()
                .map(|(k, m)| (k.to_string(), rows_of(m)))
                .collect()
        };
        let im = &self.internal_model;
        let st = &self.stabilizer;
        DesignReport {
            internal_model: named(&[("G1", &im.g1), ("G2", &im.g2), ("K", &im.k)]),
            internal_model_automatic: im.automatic,
            minimal_polynomial: im.minimal_polynomial.clone(),
            stabilizer: named(&[("A", &st.a), ("B", &st.b), ("C", &st.c), ("D", &st.d)]),
            stabilizer_automatic: st.automatic,
            control_decay: st.control_decay,
            estimation_decay: st.estimation_decay,
            extended: rows_of(&self.extended),
            injection: rows_of(&self.injection),
            h2: rows_of(&self.h2),
            extended_closed_loop: rows_of(&self.extended_closed_loop),
            extended_closed_loop_decay: self.extended_closed_loop_decay,
            extended_abscissa: self.extended_abscissa,
            property1: self.property1.as_ref().map(|p| Property1Report {
                x_m: rows_of(&p.x_m),
                z: rows_of(&p.z),
                output_residual: p.output_residual,
                internal_model_residual: p.internal_model_residual,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::eigenvalues;
    use crate::scenario::Scenario;

    fn example1() -> Model {
        Scenario::from_json(include_str!("../../../assets/presets/example1.json"))
            .expect("preset")
            .1
    }

    #[test]
    fn minimal_polynomial_keeps_jordan_multiplicity_and_drops_repeats() {
        // Harmonic: s² + 1. Constant plus ramp (a Jordan block at 0): s². Two equal harmonic
        // blocks (derogatory): still s² + 1.
        let rot = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        assert_eq!(minimal_polynomial(&rot).expect("eig"), vec![1.0, 0.0]);
        let ramp = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert_eq!(minimal_polynomial(&ramp).expect("eig"), vec![0.0, 0.0]);
        let twice = block_diag(&[&rot, &rot]);
        assert_eq!(minimal_polynomial(&twice).expect("eig"), vec![1.0, 0.0]);
    }

    #[test]
    fn companion_form_has_the_polynomial_as_characteristic_polynomial_and_is_controllable() {
        // s³ + 2 s² + 3 s + 4 → eigenvalues are its roots.
        let (g1, g2) = companion(&[4.0, 3.0, 2.0]);
        for (re, im) in eigenvalues(&g1).expect("eig") {
            let z = nalgebra::Complex::new(re, im);
            let value = z * z * z + z * z * 2.0 + z * 3.0 + 4.0;
            assert!(value.norm() < 1e-9, "root {z}: residual {value}");
        }
        // [G2, G1 G2, G1² G2] has full rank.
        let ctrb = block(&[&[Some(&g2), Some(&(&g1 * &g2)), Some(&(&g1 * &g1 * &g2))]]);
        assert_eq!(crate::linalg::rank(&ctrb, 1e-12).expect("rank"), 3);
    }

    #[test]
    fn shifted_lqr_places_both_decays_and_separation_gives_the_spectrum_of_a_c() {
        let mut m = example1();
        m.internal_model = None;
        m.stabilizer = None;
        for (bc, bo) in [(0.5, 1.0), (2.0, 0.3)] {
            m.design.control_decay = bc;
            m.design.estimation_decay = bo;
            let d = design(&m).expect("automatic design");
            assert!(d.stabilizer.control_decay > bc);
            assert!(d.stabilizer.estimation_decay > bo);
            let want = d
                .stabilizer
                .control_decay
                .min(d.stabilizer.estimation_decay);
            assert!((d.extended_closed_loop_decay - want).abs() < 1e-6);
        }
    }

    #[test]
    fn property1_solves_the_regulator_equations_of_the_extended_loop() {
        let d = design(&example1()).expect("design");
        let p1 = d.property1.as_ref().expect("𝔄_c Hurwitz");
        let s = &d.exosystem;
        // X_M S = A_cl X_M + B_cl Z + E_cl, H1 X_M = F_p, Z S = G1 Z.
        let r1 = &p1.x_m * s - (&d.a_cl * &p1.x_m + &d.b_cl * &p1.z + &d.e_cl);
        assert!(r1.amax() < 1e-9, "{r1}");
        assert!((&d.h1 * &p1.x_m - &d.plant.f).amax() < 1e-9);
        assert!((&p1.z * s - &d.internal_model.g1 * &p1.z).amax() < 1e-9);
    }
}
