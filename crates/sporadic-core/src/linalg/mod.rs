//! Small dense helpers over nalgebra that the rest of the core shares: eigenvalues and
//! spectral abscissa, the matrix exponential, Kronecker products and half-vectorization,
//! Sylvester equations, numerical rank (real and complex), block assembly, and the
//! continuous-time algebraic Riccati equation. The real Schur form is the project's own
//! ([`schur`]): nalgebra's fails on nilpotent and defective matrices.

pub mod schur;

use nalgebra::{Complex, DMatrix, DVector};

use crate::error::{CoreError, Result};

fn numerical(msg: impl Into<String>) -> CoreError {
    CoreError::Numerical(msg.into())
}

fn ensure_finite(a: &DMatrix<f64>, what: &str) -> Result<()> {
    if a.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(numerical(format!("{what}: matrix has NaN or ∞ entries")))
    }
}

/// Eigenvalues (real, imaginary) of a general real square matrix, through its real Schur form
/// ([`schur::RealSchur`]). Fails instead of looping on non-finite input.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<(f64, f64)>> {
    ensure_finite(a, "eigenvalues")?;
    schur::RealSchur::eigenvalues_of(a).map_err(|e| {
        numerical(format!(
            "the QR iteration did not converge on a {n}×{n} matrix ({} eigenvalues left)",
            e.remaining,
            n = a.nrows()
        ))
    })
}

/// One eigenvalue of the exact matrix as the computed ones stand for it: the mean of a
/// cluster (Im ≥ 0) and its algebraic multiplicity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct EigenCluster {
    pub re: f64,
    /// ≥ 0: one of each conjugate pair.
    pub im: f64,
    pub multiplicity: usize,
}

/// The distinct eigenvalues of A with their multiplicities. A backward-stable method moves an
/// eigenvalue of algebraic multiplicity k (a Jordan block of size k) by up to about
/// (ε‖A‖)^{1/k}, so computed eigenvalues are grouped by single linkage with a tolerance that
/// grows with the group: 4 (8ε)^{1/k} ‖T‖_F for a group of k (T the Schur form of the
/// balanced matrix, whose norm is the scale the errors have). The mean of a group is accurate
/// to O(ε): it is the trace of the invariant subspace divided by k.
pub(crate) fn eigenvalue_clusters(a: &DMatrix<f64>) -> Result<Vec<EigenCluster>> {
    ensure_finite(a, "eigenvalues")?;
    let schur = schur::RealSchur::new(a).map_err(|e| {
        numerical(format!(
            "the QR iteration did not converge ({} eigenvalues left)",
            e.remaining
        ))
    })?;
    let scale = schur.t.norm().max(f64::MIN_POSITIVE);
    let tol = |k: usize| 4.0 * (8.0 * f64::EPSILON).powf(1.0 / k.max(1) as f64) * scale;
    // Points in the upper half-plane; each cluster keeps its points.
    let mut clusters: Vec<Vec<(f64, f64)>> = schur
        .eigenvalues
        .iter()
        .map(|&(re, im)| vec![(re, im.abs())])
        .collect();
    let multiplicity = |c: &[(f64, f64)]| {
        let im = c.iter().map(|p| p.1).sum::<f64>() / c.len() as f64;
        // Conjugate pairs both land here: a complex eigenvalue of multiplicity k has 2k.
        if im > tol(c.len()) {
            c.len().div_ceil(2)
        } else {
            c.len()
        }
    };
    loop {
        let mut merge = None;
        'search: for i in 0..clusters.len() {
            for j in i + 1..clusters.len() {
                let k = multiplicity(&[clusters[i].clone(), clusters[j].clone()].concat());
                let d = clusters[i]
                    .iter()
                    .flat_map(|p| {
                        clusters[j]
                            .iter()
                            .map(move |q| hypot2(p.0 - q.0, p.1 - q.1))
                    })
                    .fold(f64::INFINITY, f64::min);
                if d <= tol(k) {
                    merge = Some((i, j));
                    break 'search;
                }
            }
        }
        let Some((i, j)) = merge else { break };
        let moved = clusters.swap_remove(j);
        clusters[i].extend(moved);
    }
    Ok(clusters
        .iter()
        .map(|c| EigenCluster {
            re: c.iter().map(|p| p.0).sum::<f64>() / c.len() as f64,
            im: c.iter().map(|p| p.1).sum::<f64>() / c.len() as f64,
            multiplicity: multiplicity(c),
        })
        .collect())
}

/// √(x² + y²) with + − × ÷ √ only (the same bits on every target).
fn hypot2(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}

/// max Re eig(A): the spectral abscissa. −spectral_abscissa is the decay of ẋ = A x.
pub fn spectral_abscissa(a: &DMatrix<f64>) -> Result<f64> {
    Ok(eigenvalues(a)?
        .iter()
        .map(|z| z.0)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// Eigenvalues of a symmetric matrix, ascending (symmetrized first to absorb rounding).
pub fn symmetric_eigenvalues(a: &DMatrix<f64>) -> Result<Vec<f64>> {
    ensure_finite(a, "symmetric eigenvalues")?;
    let sym = (a + a.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::try_new(sym, f64::EPSILON, 10_000 * a.nrows().max(1))
        .ok_or_else(|| numerical("symmetric eigen iteration did not converge"))?;
    let mut v: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    v.sort_by(f64::total_cmp);
    Ok(v)
}

/// Position of entry (i, j), i ≤ j, of the upper triangle of a symmetric matrix stored column
/// by column: the order of clarabel's svec, of the moment operators' vech and of the LMI's
/// symmetric unknowns.
pub(crate) fn upper_index(i: usize, j: usize) -> usize {
    j * (j + 1) / 2 + i
}

/// Number of entries of the upper triangle of an n × n matrix.
pub(crate) fn triangle_len(n: usize) -> usize {
    n * (n + 1) / 2
}

/// The 1-norm (maximum absolute column sum).
pub(crate) fn norm1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// e^A by scaling and squaring with Padé approximants (Higham, SIAM J. Matrix Anal. Appl.
/// 26(4), 2005): degree 3, 5, 7, 9 or 13 chosen from ‖A‖₁, accurate to double precision.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    ensure_finite(a, "expm")?;
    let n = a.nrows();
    if n == 0 {
        return Ok(a.clone());
    }
    const THETA: [(usize, f64); 4] = [
        (3, 1.495585217958292e-2),
        (5, 2.53939833006323e-1),
        (7, 9.504178996162932e-1),
        (9, 2.097847961257068),
    ];
    const THETA13: f64 = 5.371920351148152;
    let eye = DMatrix::<f64>::identity(n, n);
    let norm = norm1(a);
    for &(m, theta) in &THETA {
        if norm <= theta {
            let (u, v) = pade_low(a, m, &eye);
            return pade_solve(&u, &v);
        }
    }
    let s = if norm > THETA13 {
        (norm / THETA13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let scaled = a / 2f64.powi(s);
    let (u, v) = pade13(&scaled, &eye);
    let mut r = pade_solve(&u, &v)?;
    for _ in 0..s {
        r = &r * &r;
    }
    Ok(r)
}

const PADE_COEFFS: [&[f64]; 4] = [
    &[120.0, 60.0, 12.0, 1.0],
    &[30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0],
    &[
        17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
    ],
    &[
        17643225600.0,
        8821612800.0,
        2075673600.0,
        302702400.0,
        30270240.0,
        2162160.0,
        110880.0,
        3960.0,
        90.0,
        1.0,
    ],
];

fn pade_low(a: &DMatrix<f64>, m: usize, eye: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let b = PADE_COEFFS[(m - 3) / 2];
    let a2 = a * a;
    let mut power = eye.clone();
    let mut u_inner = eye * b[1];
    let mut v = eye * b[0];
    for k in 1..=m / 2 {
        power = &power * &a2;
        u_inner += &power * b[2 * k + 1];
        v += &power * b[2 * k];
    }
    (a * u_inner, v)
}

fn pade13(a: &DMatrix<f64>, eye: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    const B: [f64; 14] = [
        64764752532480000.0,
        32382376266240000.0,
        7771770303897600.0,
        1187353796428800.0,
        129060195264000.0,
        10559470521600.0,
        670442572800.0,
        33522128640.0,
        1323241920.0,
        40840800.0,
        960960.0,
        16380.0,
        182.0,
        1.0,
    ];
    let a2 = a * a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_hi = &a6 * (&a6 * B[13] + &a4 * B[11] + &a2 * B[9]);
    let u = a * (u_hi + &a6 * B[7] + &a4 * B[5] + &a2 * B[3] + eye * B[1]);
    let v_hi = &a6 * (&a6 * B[12] + &a4 * B[10] + &a2 * B[8]);
    let v = v_hi + &a6 * B[6] + &a4 * B[4] + &a2 * B[2] + eye * B[0];
    (u, v)
}

fn pade_solve(u: &DMatrix<f64>, v: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let lu = (v - u).lu();
    lu.solve(&(v + u))
        .ok_or_else(|| numerical("expm: singular Padé denominator"))
}

/// Kronecker product A ⊗ B.
pub(crate) fn kron(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let (ar, ac) = a.shape();
    let (br, bc) = b.shape();
    let mut out = DMatrix::zeros(ar * br, ac * bc);
    for j in 0..ac {
        for i in 0..ar {
            let aij = a[(i, j)];
            if aij != 0.0 {
                out.view_mut((i * br, j * bc), (br, bc))
                    .copy_from(&(b * aij));
            }
        }
    }
    out
}

/// Solves A X + X B = C (A n×n, B m×m, C n×m) through the Kronecker form
/// (I ⊗ A + Bᵀ ⊗ I) vec X = vec C; unique when σ(A) ∩ σ(−B) = ∅.
pub fn solve_sylvester(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    SylvesterOperator::new(a, b).solve(c)
}

/// X ↦ A X + X B in its Kronecker form, LU-factored once for many right-hand sides
/// ([`solve_sylvester`] solves one).
pub(crate) struct SylvesterOperator {
    shape: (usize, usize),
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

impl SylvesterOperator {
    pub(crate) fn new(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Self {
        let (n, m) = (a.nrows(), b.nrows());
        let op = kron(&DMatrix::identity(m, m), a) + kron(&b.transpose(), &DMatrix::identity(n, n));
        Self {
            shape: (n, m),
            lu: op.lu(),
        }
    }

    /// The X with A X + X B = C; an error when the operator is (numerically) singular or the
    /// solution not finite.
    pub(crate) fn solve(&self, c: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let rhs = DVector::from_column_slice(c.as_slice());
        let x = self
            .lu
            .solve(&rhs)
            .ok_or_else(|| numerical("Sylvester equation: singular system"))?;
        if !x.iter().all(|v| v.is_finite()) {
            return Err(numerical("Sylvester equation: solution is not finite"));
        }
        Ok(DMatrix::from_column_slice(
            self.shape.0,
            self.shape.1,
            x.as_slice(),
        ))
    }
}

/// Solves a square system by LU, refusing a (numerically) singular one.
pub(crate) fn solve_square(a: &DMatrix<f64>, b: &DVector<f64>, what: &str) -> Result<DVector<f64>> {
    let x = a
        .clone()
        .lu()
        .solve(b)
        .ok_or_else(|| numerical(format!("{what}: singular system")))?;
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(numerical(format!("{what}: solution is not finite")))
    }
}

/// Numerical rank of a real matrix: singular values above `rel_tol · σ_max` (and above an
/// absolute floor for an all-zero matrix).
pub(crate) fn rank(a: &DMatrix<f64>, rel_tol: f64) -> Result<usize> {
    ensure_finite(a, "rank")?;
    if a.is_empty() {
        return Ok(0);
    }
    let sv = a.clone().svd(false, false).singular_values;
    Ok(count_above(sv.iter().copied(), rel_tol))
}

/// Smallest singular value relative to the largest (1 for an empty matrix).
pub(crate) fn relative_min_singular_value_complex(a: &DMatrix<Complex<f64>>) -> f64 {
    if a.is_empty() {
        return 1.0;
    }
    let sv = a.clone().svd(false, false).singular_values;
    let max = sv.iter().copied().fold(0.0, f64::max);
    let min = sv.iter().copied().fold(f64::INFINITY, f64::min);
    if max == 0.0 { 0.0 } else { min / max }
}

/// Numerical rank of a complex matrix (PBH tests at complex eigenvalues).
pub(crate) fn rank_complex(a: &DMatrix<Complex<f64>>, rel_tol: f64) -> usize {
    if a.is_empty() {
        return 0;
    }
    let sv = a.clone().svd(false, false).singular_values;
    count_above(sv.iter().copied(), rel_tol)
}

fn count_above(sv: impl Iterator<Item = f64> + Clone, rel_tol: f64) -> usize {
    let max = sv.clone().fold(0.0, f64::max);
    let floor = (rel_tol * max).max(f64::MIN_POSITIVE);
    sv.filter(|&s| s > floor).count()
}

/// The real matrix as a complex one.
pub(crate) fn complexify(a: &DMatrix<f64>) -> DMatrix<Complex<f64>> {
    a.map(|x| Complex::new(x, 0.0))
}

/// Stacks blocks given row by row; `None` is a zero block sized by its row and column.
pub fn block(rows: &[&[Option<&DMatrix<f64>>]]) -> DMatrix<f64> {
    let heights: Vec<usize> = rows
        .iter()
        .map(|r| r.iter().flatten().map(|m| m.nrows()).next().unwrap_or(0))
        .collect();
    let ncols = rows.first().map_or(0, |r| r.len());
    let widths: Vec<usize> = (0..ncols)
        .map(|j| {
            rows.iter()
                .filter_map(|r| r[j])
                .map(|m| m.ncols())
                .next()
                .unwrap_or(0)
        })
        .collect();
    let mut out = DMatrix::zeros(heights.iter().sum(), widths.iter().sum());
    let mut r0 = 0;
    for (i, row) in rows.iter().enumerate() {
        let mut c0 = 0;
        for (j, m) in row.iter().enumerate() {
            if let Some(m) = m {
                out.view_mut((r0, c0), (heights[i], widths[j]))
                    .copy_from(*m);
            }
            c0 += widths[j];
        }
        r0 += heights[i];
    }
    out
}

/// Block-diagonal matrix.
pub fn block_diag(blocks: &[&DMatrix<f64>]) -> DMatrix<f64> {
    let n: usize = blocks.iter().map(|b| b.nrows()).sum();
    let m: usize = blocks.iter().map(|b| b.ncols()).sum();
    let mut out = DMatrix::zeros(n, m);
    let (mut r, mut c) = (0, 0);
    for b in blocks {
        out.view_mut((r, c), b.shape()).copy_from(*b);
        r += b.nrows();
        c += b.ncols();
    }
    out
}

/// The matrix sign function of a square matrix with no eigenvalue on the imaginary axis:
/// S = lim Z_k, Z_{k+1} = (Z_k/c_k + c_k Z_k⁻¹)/2 from Z_0 = A, with determinant scaling
/// c_k = |det Z_k|^{1/n} (Newton's iteration; Roberts 1980, Byers 1987). (I + S)/2 projects
/// onto A's invariant subspace for its eigenvalues with Re > 0, along the one for Re < 0.
pub(crate) fn matrix_sign(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let dim = a.nrows();
    let mut z = a.clone();
    for _ in 0..100 {
        let lu = z.clone().lu();
        let log_det: f64 = (0..dim).map(|i| lu.u()[(i, i)].abs().ln()).sum();
        if !log_det.is_finite() {
            return Err(numerical(
                "an eigenvalue on the imaginary axis (sign iteration hit a singular matrix)",
            ));
        }
        let c = (log_det / dim as f64).exp();
        let z_inv = lu
            .try_inverse()
            .ok_or_else(|| numerical("a singular sign iterate"))?;
        let next = (&z / c + z_inv * c) * 0.5;
        let change = norm1(&(&next - &z));
        z = next;
        if change <= 1e-13 * norm1(&z) {
            return Ok(z);
        }
    }
    Err(numerical(
        "eigenvalues too near the imaginary axis (the sign iteration did not converge)",
    ))
}

/// The stabilizing solution X = Xᵀ ⪰ 0 of the continuous-time algebraic Riccati equation
/// AᵀX + XA − X B R⁻¹ Bᵀ X + Q = 0, by the matrix sign function of the Hamiltonian
/// [[A, −BR⁻¹Bᵀ], [−Q, −Aᵀ]] (Newton iteration with determinant scaling; Roberts 1980,
/// Byers 1987). Requires (A, B) stabilizable and (Q^½, A) detectable, i.e. no Hamiltonian
/// eigenvalue on the imaginary axis; otherwise it reports a numerical failure.
pub(crate) fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let r_inv = r
        .clone()
        .try_inverse()
        .ok_or_else(|| numerical("Riccati: R is singular"))?;
    let g = b * r_inv * b.transpose();
    let hamiltonian = block(&[&[Some(a), Some(&-&g)], &[Some(&-q), Some(&-a.transpose())]]);
    let z = matrix_sign(&hamiltonian).map_err(|e| match e {
        CoreError::Numerical(m) => numerical(format!("Riccati: the Hamiltonian has {m}")),
        other => other,
    })?;
    let w11 = z.view((0, 0), (n, n)).into_owned();
    let w12 = z.view((0, n), (n, n)).into_owned();
    let w21 = z.view((n, 0), (n, n)).into_owned();
    let w22 = z.view((n, n), (n, n)).into_owned();
    let eye = DMatrix::<f64>::identity(n, n);
    let lhs = block(&[&[Some(&w12)], &[Some(&(&w22 + &eye))]]);
    let rhs = -block(&[&[Some(&(&w11 + &eye))], &[Some(&w21)]]);
    let x = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| numerical(format!("Riccati: least-squares solve failed: {e}")))?;
    let x = (&x + x.transpose()) * 0.5;
    let residual = a.transpose() * &x + &x * a - &x * &g * &x + q;
    let scale = 1.0 + norm1(q) + norm1(&x) * (norm1(a) + norm1(&g) * norm1(&x));
    if norm1(&residual) > 1e-8 * scale {
        return Err(numerical(format!(
            "Riccati: residual {:.2e} too large",
            norm1(&residual)
        )));
    }
    // Only the stabilizing solution is wanted (an unstabilizable pair can still give one).
    if spectral_abscissa(&(a - &g * &x))? >= 0.0 {
        return Err(numerical(
            "Riccati: no stabilizing solution ((A, B) not stabilizable)",
        ));
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_a_rotation_generator_is_a_rotation() {
        for t in [1e-3, 0.3, 2.0, 40.0] {
            let a = DMatrix::from_row_slice(2, 2, &[0.0, t, -t, 0.0]);
            let e = expm(&a).expect("expm");
            let want = DMatrix::from_row_slice(2, 2, &[t.cos(), t.sin(), -t.sin(), t.cos()]);
            assert!((e - want).amax() < 1e-13 * (1.0 + t), "t = {t}");
        }
    }

    #[test]
    fn expm_of_a_jordan_block_has_the_polynomial_term() {
        let a =
            DMatrix::from_row_slice(3, 3, &[-1.0, 1.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0, -1.0]) * 3.0;
        let e = expm(&a).expect("expm");
        let em3 = (-3.0f64).exp();
        let want = DMatrix::from_row_slice(
            3,
            3,
            &[
                em3,
                3.0 * em3,
                4.5 * em3,
                0.0,
                em3,
                3.0 * em3,
                0.0,
                0.0,
                em3,
            ],
        );
        assert!((e - want).amax() < 1e-14);
    }

    #[test]
    fn sylvester_solution_satisfies_the_equation() {
        let a = DMatrix::from_row_slice(3, 3, &[-2.0, 1.0, 0.0, 0.5, -3.0, 1.0, 0.0, 0.2, -1.0]);
        let b = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let c = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let x = solve_sylvester(&a, &b, &c).expect("unique");
        assert!((&a * &x + &x * &b - c).amax() < 1e-12);
    }

    #[test]
    fn care_gives_the_stabilizing_solution_of_a_double_integrator() {
        // A = [[0,1],[0,0]], B = [0;1], Q = I, R = 1: X = [[√3, 1], [1, √3]].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let x = care(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).expect("care");
        let s3 = 3f64.sqrt();
        let want = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
        assert!((x - want).amax() < 1e-12);
    }

    #[test]
    fn care_refuses_an_unstabilizable_pair() {
        // The unstable mode +1 is not reachable from B.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        assert!(care(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).is_err());
    }

    #[test]
    fn block_assembly_places_zero_blocks() {
        let a = DMatrix::from_element(2, 2, 1.0);
        let b = DMatrix::from_element(2, 1, 2.0);
        let c = DMatrix::from_element(1, 1, 3.0);
        let m = block(&[&[Some(&a), Some(&b)], &[None, Some(&c)]]);
        assert_eq!(m.shape(), (3, 3));
        assert_eq!(m[(2, 0)], 0.0);
        assert_eq!(m[(2, 2)], 3.0);
        assert_eq!(m[(0, 2)], 2.0);
    }
}
