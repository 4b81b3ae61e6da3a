//! Exact mean and second moment of the sampled error system (docs/math.md §5, §7), which the
//! paper does not have: flows are linear and jumps arrive at rate λ, so the moments solve
//! linear ODEs exactly.
//!
//! ```text
//! d/dt E[χ̃]     = M̄ E[χ̃],                 M̄ = M + λ (N − I)
//! d/dt E[χ̃χ̃ᵀ]  = 𝓛(X) = M X + X Mᵀ + λ (N X Nᵀ − X)
//! ```
//!
//! with M the error flow [[𝔄 − Q H2, −Q], [−H2 𝔄 + R H2, R]], R = W + H2 Q (the innovation
//! flow), and N = diag(I_n, 0_p) the reset. 𝓛 maps symmetric matrices to symmetric ones, and
//! its spectral abscissa is attained there (it generates a positive semigroup on the PSD cone),
//! so it is represented on the half-vectorization: dimension d(d+1)/2 instead of d².
//!
//! The full closed loop (x̃_α, χ̃) has flow [[𝔄_c, −𝔅_c H], [0, M]] and jump diag(I, N). Its
//! second-moment operator is block triangular in (X_αα, X_αχ, X_χχ): X_χχ evolves by 𝓛,
//! X_αχ by Y ↦ 𝔄_c Y + Y M̄ᵀ, X_αα by X ↦ 𝔄_c X + X 𝔄_cᵀ (x̃_α does not jump). Its spectral
//! abscissa is therefore max(α(𝓛), α(𝔄_c) + α(M̄), 2 α(𝔄_c)), exact and cheap; a test checks it
//! against the brute-force operator on the full state.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::closed_loop::ClosedLoop;
use crate::design::Design;
use crate::error::Result;
use crate::linalg::{expm, spectral_abscissa, triangle_len, upper_index};
use crate::rates::SamplingRate;

/// M, the flow of χ̃ between samples [eq:17].
pub fn error_flow(design: &Design, q: &DMatrix<f64>, w: &DMatrix<f64>) -> DMatrix<f64> {
    let a = &design.extended;
    let h2 = &design.h2;
    let r = innovation_flow(design, q, w);
    let (n, p) = (design.n, design.dims.outputs);
    let mut m = DMatrix::zeros(n + p, n + p);
    m.view_mut((0, 0), (n, n)).copy_from(&(a - q * h2));
    m.view_mut((0, n), (n, p)).copy_from(&-q);
    m.view_mut((n, 0), (p, n)).copy_from(&(-(h2 * a) + &r * h2));
    m.view_mut((n, n), (p, p)).copy_from(&r);
    m
}

/// R = W + H2 Q (p × p): the flow of χ̃2, not the R of the regulator equations.
pub fn innovation_flow(design: &Design, q: &DMatrix<f64>, w: &DMatrix<f64>) -> DMatrix<f64> {
    w + &design.h2 * q
}

/// N = diag(I_n, 0_p): the reset of χ̃ at a sample [eq:19a].
pub fn jump_reset(n: usize, p: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n + p, n + p, |i, j| if i == j && i < n { 1.0 } else { 0.0 })
}

/// M̄ = M + λ (J − I): the generator of E[x] for a flow M with jumps x ↦ J x at rate λ.
pub fn mean_generator(
    flow: &DMatrix<f64>,
    jump: &DMatrix<f64>,
    rate: SamplingRate,
) -> DMatrix<f64> {
    let d = flow.nrows();
    flow + (jump - DMatrix::<f64>::identity(d, d)) * rate.get()
}

/// 𝓛(X) = F X + X Fᵀ + λ (J X Jᵀ − X) on the half-vectorization of symmetric matrices.
/// Coordinates are the upper-triangle entries; the basis element of (i, j) is
/// e_i e_jᵀ + e_j e_iᵀ (i < j) or e_i e_iᵀ.
pub fn second_moment_generator(
    flow: &DMatrix<f64>,
    jump: &DMatrix<f64>,
    rate: SamplingRate,
) -> DMatrix<f64> {
    let rate = rate.get();
    let d = flow.nrows();
    let dim = triangle_len(d);
    let mut op = DMatrix::zeros(dim, dim);
    let mut fe = DMatrix::zeros(d, d);
    let mut je = DMatrix::zeros(d, d);
    for j in 0..d {
        for i in 0..=j {
            // F E with E = e_i e_jᵀ + e_j e_iᵀ (or e_i e_iᵀ): column i of F goes to column j,
            // column j of F to column i; likewise J E. Then Y = F E + (F E)ᵀ + λ (J E Jᵀ − E).
            fe.fill(0.0);
            je.fill(0.0);
            fe.set_column(j, &flow.column(i));
            je.set_column(j, &jump.column(i));
            if i != j {
                fe.set_column(i, &flow.column(j));
                je.set_column(i, &jump.column(j));
            }
            let col = upper_index(i, j);
            for l in 0..d {
                for k in 0..=l {
                    // (J E Jᵀ)_{k,l} = Σ_c (J E)_{k,c} J_{l,c}; J E has two non-zero columns.
                    let mut jej = je[(k, j)] * jump[(l, j)];
                    if i != j {
                        jej += je[(k, i)] * jump[(l, i)];
                    }
                    op[(upper_index(k, l), col)] = fe[(k, l)] + fe[(l, k)] + rate * jej;
                }
            }
            op[(col, col)] -= rate;
        }
    }
    op
}

/// Exact rates of a design (docs/math.md's conventions: mean-square rates on E‖·‖², mean
/// rates on ‖E ·‖).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct ExactRates {
    /// −α(𝓛): E‖χ̃(t)‖² ≤ c e^{−rt} exactly for every r below it.
    pub ms_decay_rate: f64,
    /// −α(M̄): ‖E χ̃(t)‖ rate.
    pub mean_decay_rate: f64,
    /// Mean-square rate of the full closed loop (x̃_α, χ̃).
    pub full_loop_ms_decay_rate: f64,
    /// Mean rate of the full closed loop.
    pub full_loop_mean_decay_rate: f64,
    /// The full loop's mean-square rate is positive.
    pub mean_square_stable: bool,
}

/// The exact rates of the design with observer (Q, W) at sampling rate λ.
pub fn exact_rates(
    design: &Design,
    q: &DMatrix<f64>,
    w: &DMatrix<f64>,
    rate: SamplingRate,
) -> Result<ExactRates> {
    let m = error_flow(design, q, w);
    let reset = jump_reset(design.n, design.dims.outputs);
    let mean_abscissa = spectral_abscissa(&mean_generator(&m, &reset, rate))?;
    let ms_abscissa = spectral_abscissa(&second_moment_generator(&m, &reset, rate))?;
    let ac = -design.extended_closed_loop_decay;
    let full_ms = ms_abscissa.max(ac + mean_abscissa).max(2.0 * ac);
    let full_mean = mean_abscissa.max(ac);
    Ok(ExactRates {
        ms_decay_rate: -ms_abscissa,
        mean_decay_rate: -mean_abscissa,
        full_loop_ms_decay_rate: -full_ms,
        full_loop_mean_decay_rate: -full_mean,
        mean_square_stable: full_ms < 0.0,
    })
}

/// The full error system (x̃_α, χ̃) of docs/math.md §5: flow [[𝔄_c, −𝔅_c H], [0, M]] with
/// H = [H2, 0], jump diag(I_n, N).
pub fn full_error_system(design: &Design, m: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, p) = (design.n, design.dims.outputs);
    let mut h = DMatrix::zeros(p, n + p);
    h.view_mut((0, 0), (p, n)).copy_from(&design.h2);
    let coupling = -(&design.injection * h);
    let flow = crate::linalg::block(&[
        &[Some(&design.extended_closed_loop), Some(&coupling)],
        &[None, Some(m)],
    ]);
    let jump = crate::linalg::block_diag(&[&DMatrix::identity(n, n), &jump_reset(n, p)]);
    (flow, jump)
}

/// E‖x(t)‖² on the grid t_k = k h, k = 0..=steps, for x' = F x with jumps x ↦ J x at rate λ
/// from a deterministic x(0) = `x0`: X(t) = e^{𝓛t} x₀x₀ᵀ, E‖x‖² = tr X.
pub fn second_moment_trajectory(
    flow: &DMatrix<f64>,
    jump: &DMatrix<f64>,
    rate: SamplingRate,
    x0: &DVector<f64>,
    step: f64,
    steps: usize,
) -> Result<Vec<f64>> {
    let trace = quadratic_readout(&DMatrix::identity(flow.nrows(), flow.nrows()));
    let mut out = second_moment_readouts(flow, jump, rate, x0, None, &[trace], step, steps)?;
    Ok(out.swap_remove(0))
}

/// The linear functional X ↦ tr(C X Cᵀ) = ⟨CᵀC, X⟩ on the half-vectorization (the
/// off-diagonal coordinates count twice).
pub fn quadratic_readout(c: &DMatrix<f64>) -> DVector<f64> {
    let g = c.transpose() * c;
    let d = g.nrows();
    let mut out = DVector::zeros(triangle_len(d));
    for j in 0..d {
        for i in 0..=j {
            out[upper_index(i, j)] = if i == j { g[(i, i)] } else { 2.0 * g[(i, j)] };
        }
    }
    out
}

/// Readouts ⟨r, vech X(t)⟩ on the grid of the second moment of x' = F x with jumps x ↦ J x
/// at rate λ, from x(0) = `x0`, with an optional constant input: X' = 𝓛(X) + B (measurement
/// noise at the resets, docs/math.md §11). The step is exact for both (Van Loan:
/// exp([[𝓛h, Bh], [0, 0]]) carries ∫₀ʰ e^{𝓛s} ds B in its last column).
#[allow(clippy::too_many_arguments)]
pub fn second_moment_readouts(
    flow: &DMatrix<f64>,
    jump: &DMatrix<f64>,
    rate: SamplingRate,
    x0: &DVector<f64>,
    input: Option<&DVector<f64>>,
    readouts: &[DVector<f64>],
    step: f64,
    steps: usize,
) -> Result<Vec<Vec<f64>>> {
    let d = flow.nrows();
    let dim = triangle_len(d);
    let op = second_moment_generator(flow, jump, rate);
    let (propagator, offset) = match input {
        None => (expm(&(op * step))?, None),
        Some(b) => {
            let mut big = DMatrix::zeros(dim + 1, dim + 1);
            big.view_mut((0, 0), (dim, dim)).copy_from(&(op * step));
            big.view_mut((0, dim), (dim, 1)).copy_from(&(b * step));
            let e = expm(&big)?;
            (
                e.view((0, 0), (dim, dim)).into_owned(),
                Some(e.view((0, dim), (dim, 1)).column(0).into_owned()),
            )
        }
    };
    let mut x = DVector::zeros(dim);
    for j in 0..d {
        for i in 0..=j {
            x[upper_index(i, j)] = x0[i] * x0[j];
        }
    }
    if steps + 1 < 2 * BABY_STEPS {
        return Ok(readouts_step_by_step(
            &propagator,
            offset.as_ref(),
            x,
            readouts,
            steps,
        ));
    }
    // The affine step x ↦ Ψx + c as one linear map on z = (x, 1) when there is an input.
    let (psi, z0, width) = match &offset {
        None => (propagator, x, dim),
        Some(c) => {
            let mut psi = DMatrix::zeros(dim + 1, dim + 1);
            psi.view_mut((0, 0), (dim, dim)).copy_from(&propagator);
            psi.view_mut((0, dim), (dim, 1)).copy_from(c);
            psi[(dim, dim)] = 1.0;
            let mut z = DVector::zeros(dim + 1);
            z.rows_mut(0, dim).copy_from(&x);
            z[dim] = 1.0;
            (psi, z, dim + 1)
        }
    };
    Ok(readouts_baby_step_giant_step(
        &psi, &z0, width, dim, readouts, steps,
    ))
}

/// The baby steps of [`readouts_baby_step_giant_step`] (a power of two: the giant step
/// Ψ^B is B = 2⁶ by six squarings).
const BABY_STEPS: usize = 64;

/// ⟨r, x_k⟩ for k = 0..=steps, x_k = Ψ x_{k−1} + c: one product by Ψ per step
/// (dim² each), for short horizons.
fn readouts_step_by_step(
    propagator: &DMatrix<f64>,
    offset: Option<&DVector<f64>>,
    mut x: DVector<f64>,
    readouts: &[DVector<f64>],
    steps: usize,
) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = readouts
        .iter()
        .map(|_| Vec::with_capacity(steps + 1))
        .collect();
    for k in 0..=steps {
        if k > 0 {
            x = propagator * &x;
            if let Some(c) = offset {
                x += c;
            }
        }
        for (series, r) in out.iter_mut().zip(readouts) {
            series.push(r.dot(&x));
        }
    }
    out
}

/// ⟨r, Ψ^k z₀⟩ for k = 0..=steps by baby steps and giant steps: with k = jB + i (i < B),
/// ⟨r, Ψ^k z₀⟩ = ⟨(Ψ^B)ᵀʲ r, Ψ^i z₀⟩. B baby steps Ψ^i z₀, six squarings for Ψ^B, and
/// per readout steps/B giant steps (Ψ^B)ᵀ u: about a fifth of the products of stepping
/// every grid time (a 2000 × 6000 Monte-Carlo of Example 1 spent 6 % of its time in those).
/// The readouts are those of the step-by-step recursion but for rounding (the same matrices,
/// multiplied in another order). `r` reads the first `dim` of z's `width` coordinates.
fn readouts_baby_step_giant_step(
    psi: &DMatrix<f64>,
    z0: &DVector<f64>,
    width: usize,
    dim: usize,
    readouts: &[DVector<f64>],
    steps: usize,
) -> Vec<Vec<f64>> {
    let mut baby = DMatrix::zeros(width, BABY_STEPS);
    baby.set_column(0, z0);
    for i in 1..BABY_STEPS {
        let next = psi * baby.column(i - 1);
        baby.set_column(i, &next);
    }
    let mut giant = psi.clone();
    for _ in 0..BABY_STEPS.trailing_zeros() {
        giant = &giant * &giant;
    }
    let times = steps + 1;
    readouts
        .iter()
        .map(|r| {
            let mut u = DVector::zeros(width);
            u.rows_mut(0, dim).copy_from(r);
            let mut series = Vec::with_capacity(times);
            while series.len() < times {
                let block = baby.tr_mul(&u);
                let take = BABY_STEPS.min(times - series.len());
                series.extend(block.iter().take(take));
                if series.len() < times {
                    u = giant.tr_mul(&u);
                }
            }
            series
        })
        .collect()
}

/// The exact cost of measurement noise under Poisson sampling (docs/math.md §11).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct NoiseMoments {
    /// E‖e_p(t)‖² on the grid, with the noise (σ = 0: the noiseless second moment).
    pub ms_e_p: Vec<f64>,
    /// lim E‖e_p(t)‖² (absent when the full loop is not mean-square stable: no limit).
    pub stationary_ms_e_p: Option<f64>,
    /// lim E‖χ̃(t)‖².
    pub stationary_ms_chi_tilde: Option<f64>,
}

/// E‖e_p(t)‖² with measurement noise of standard deviation σ on each sample, and its limit:
/// the full loop (x̃_α, χ̃) with the noise entering χ̃₂ at the resets, Y' = 𝓛_F Y + λσ² Ē Ēᵀ,
/// and lim = −𝓛_F⁻¹ applied to the input (when 𝓛_F is Hurwitz). e_p = H2 x̃_α (Property 1
/// and the design model as the plant).
#[allow(clippy::too_many_arguments)]
pub fn noise_moments(
    design: &Design,
    q: &DMatrix<f64>,
    w: &DMatrix<f64>,
    rate: SamplingRate,
    sigma: f64,
    x0: &DVector<f64>,
    step: f64,
    steps: usize,
) -> Result<NoiseMoments> {
    let (n, p) = (design.n, design.dims.outputs);
    let m = error_flow(design, q, w);
    let (flow, jump) = full_error_system(design, &m);
    let d = 2 * n + p;
    let dim = triangle_len(d);
    // λσ² vech(Ē Ēᵀ): the noise enters the last p coordinates (χ̃₂).
    let mut input = DVector::zeros(dim);
    for i in (d - p)..d {
        input[upper_index(i, i)] = rate.get() * sigma * sigma;
    }
    let mut c_e = DMatrix::zeros(p, d);
    c_e.view_mut((0, 0), (p, n)).copy_from(&design.h2);
    let read_e = quadratic_readout(&c_e);
    let mut c_chi = DMatrix::zeros(n + p, d);
    c_chi.view_mut((0, n), (n + p, n + p)).fill_with_identity();
    let read_chi = quadratic_readout(&c_chi);
    let traj = second_moment_readouts(
        &flow,
        &jump,
        rate,
        x0,
        (sigma > 0.0).then_some(&input),
        std::slice::from_ref(&read_e),
        step,
        steps,
    )?;
    let op = second_moment_generator(&flow, &jump, rate);
    let stable = spectral_abscissa(&op)? < 0.0;
    let stationary = if stable {
        let y = crate::linalg::solve_square(&op, &(-&input), "stationary second moment")?;
        Some((read_e.dot(&y), read_chi.dot(&y)))
    } else {
        None
    };
    Ok(NoiseMoments {
        ms_e_p: traj.into_iter().next().unwrap_or_default(),
        stationary_ms_e_p: stationary.map(|s| s.0),
        stationary_ms_chi_tilde: stationary.map(|s| s.1),
    })
}

/// E[s(t)] on the grid for a linear flow F with jumps s ↦ J s at Poisson rate λ:
/// d/dt E[s] = (F + λ (J − I)) E[s].
pub fn mean_trajectory(
    flow: &DMatrix<f64>,
    jump: &DMatrix<f64>,
    rate: SamplingRate,
    s0: &DVector<f64>,
    step: f64,
    steps: usize,
) -> Result<Vec<DVector<f64>>> {
    let propagator = expm(&(mean_generator(flow, jump, rate) * step))?;
    let mut out = Vec::with_capacity(steps + 1);
    let mut s = s0.clone();
    out.push(s.clone());
    for _ in 0..steps {
        s = &propagator * &s;
        out.push(s.clone());
    }
    Ok(out)
}

/// Exact moment trajectories in time, what the Monte-Carlo is compared against.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MomentTrajectories {
    /// E[e_p(t)], indexed [time][component]. Exact for any linear plant (also a "true" plant
    /// that differs from the design model): the mean obeys a linear ODE under Poisson jumps.
    pub mean_e_p: Vec<Vec<f64>>,
    /// E‖χ̃(t)‖² (None when the simulated plant differs from the design model: χ̃ is then no
    /// longer autonomous).
    pub ms_chi_tilde: Option<Vec<f64>>,
    /// E‖x̃(t)‖², x̃ = (x̃_α, χ̃), under the same condition.
    pub ms_full_state: Option<Vec<f64>>,
}

/// E[e_p(t)] on t_k = k h, [time][component], for the closed loop `cl` (any plant) from its
/// deterministic initial state s0, under Poisson sampling at rate λ.
pub fn exact_mean_e_p(
    cl: &ClosedLoop,
    rate: SamplingRate,
    s0: &DVector<f64>,
    step: f64,
    steps: usize,
) -> Result<Vec<Vec<f64>>> {
    let means = mean_trajectory(&cl.flow, &cl.jump, rate, s0, step, steps)?;
    Ok(means
        .iter()
        .map(|s| (&cl.error_output * s).iter().copied().collect())
        .collect())
}

/// E‖χ̃‖² and, when asked for, E‖x̃‖² on the grid.
pub type SecondMoments = (Vec<f64>, Option<Vec<f64>>);

/// (E‖χ̃‖², E‖x̃‖²) on t_k = k h from the deterministic initial state s0 of the closed loop
/// `cl` built around the design model with observer (Q, W); None when the loop has no χ̃ or
/// x̃_α read-out (Property 1 unavailable). E‖x̃‖² only when `full_state` (it costs the most).
#[allow(clippy::too_many_arguments)]
pub fn exact_second_moments(
    design: &Design,
    q: &DMatrix<f64>,
    w: &DMatrix<f64>,
    rate: SamplingRate,
    cl: &ClosedLoop,
    s0: &DVector<f64>,
    step: f64,
    steps: usize,
    full_state: bool,
) -> Result<Option<SecondMoments>> {
    let (Some(tchi), Some(talpha)) = (&cl.chi_tilde, &cl.x_alpha_tilde) else {
        return Ok(None);
    };
    let (n, p) = (design.n, design.dims.outputs);
    let m = error_flow(design, q, w);
    let chi0 = tchi * s0;
    let ms_chi = second_moment_trajectory(&m, &jump_reset(n, p), rate, &chi0, step, steps)?;
    if !full_state {
        return Ok(Some((ms_chi, None)));
    }
    let (flow, jump) = full_error_system(design, &m);
    let mut x0 = DVector::zeros(2 * n + p);
    x0.rows_mut(0, n).copy_from(&(talpha * s0));
    x0.rows_mut(n, n + p).copy_from(&chi0);
    let ms_full = second_moment_trajectory(&flow, &jump, rate, &x0, step, steps)?;
    Ok(Some((ms_chi, Some(ms_full))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::kron;

    /// A stable flow with a general jump and a constant input, the second moment read at
    /// every grid time: the baby-step/giant-step readouts agree with e^{𝓛 t_k} applied
    /// directly (Van Loan's block for the input) to 1e-12, over a horizon of thousands of
    /// steps, and with the step-by-step recursion of a short horizon.
    #[test]
    fn readouts_by_giant_steps_agree_with_the_exponential_at_every_time() {
        let d = 4;
        let flow = DMatrix::from_fn(d, d, |i, j| {
            ((i * 5 + j * 3) % 7) as f64 * 0.3 - 0.9 + if i == j { -1.5 } else { 0.0 }
        });
        let jump = DMatrix::from_fn(d, d, |i, j| {
            if i == j {
                0.4
            } else {
                0.1 * (i as f64 - j as f64)
            }
        });
        let rate = SamplingRate(2.5);
        let x0 = DVector::from_fn(d, |i, _| 1.0 - 0.4 * i as f64);
        let dim = triangle_len(d);
        let input = DVector::from_fn(dim, |i, _| 0.05 * (i % 3) as f64);
        let readouts = [
            quadratic_readout(&DMatrix::identity(d, d)),
            quadratic_readout(&DMatrix::from_fn(1, d, |_, j| j as f64 - 1.0)),
        ];
        let (step, steps) = (0.01, 3000);
        let got = second_moment_readouts(
            &flow,
            &jump,
            rate,
            &x0,
            Some(&input),
            &readouts,
            step,
            steps,
        )
        .expect("readouts");
        let op = second_moment_generator(&flow, &jump, rate);
        let mut x = DVector::zeros(dim + 1);
        for j in 0..d {
            for i in 0..=j {
                x[upper_index(i, j)] = x0[i] * x0[j];
            }
        }
        x[dim] = 1.0;
        for k in [0, 1, 63, 64, 65, 1000, 2047, 3000] {
            let mut big = DMatrix::zeros(dim + 1, dim + 1);
            big.view_mut((0, 0), (dim, dim))
                .copy_from(&(&op * (k as f64 * step)));
            big.view_mut((0, dim), (dim, 1))
                .copy_from(&(&input * (k as f64 * step)));
            let at = expm(&big).expect("expm") * &x;
            for (series, r) in got.iter().zip(&readouts) {
                let want = r.dot(&at.rows(0, dim));
                assert!(
                    (series[k] - want).abs() <= 1e-12 * want.abs().max(1e-3),
                    "k = {k}: {} against {want}",
                    series[k]
                );
            }
        }
        // 127 grid times step by step, 128 by giant steps: the same numbers but for rounding.
        let stepped =
            second_moment_readouts(&flow, &jump, rate, &x0, Some(&input), &readouts, step, 126)
                .expect("readouts");
        let giant =
            second_moment_readouts(&flow, &jump, rate, &x0, Some(&input), &readouts, step, 127)
                .expect("readouts");
        for (a, b) in giant.iter().zip(&stepped) {
            assert_eq!((a.len(), b.len()), (128, 127));
            for (k, (u, v)) in a.iter().zip(b).enumerate() {
                assert!((u - v).abs() <= 1e-13 * v.abs(), "k = {k}: {u} against {v}");
            }
        }
        assert_eq!(got[0].len(), steps + 1);
    }

    /// 𝓛 on vech against the full Kronecker form I ⊗ M + M ⊗ I + λ (N ⊗ N − I) (column-major
    /// vec) applied to a symmetric matrix.
    #[test]
    fn vech_operator_matches_kronecker_form_on_symmetric_matrices() {
        let d = 4;
        let m = DMatrix::from_fn(d, d, |i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 2.0 + if i == j { -1.0 } else { 0.0 }
        });
        let rate = 1.7;
        // A general (non-diagonal) jump, as the full closed loop has.
        let nmat = DMatrix::from_fn(d, d, |i, j| {
            if i == j {
                0.5 + 0.1 * i as f64
            } else {
                0.2 * ((i + 2 * j) % 3) as f64 - 0.2
            }
        });
        let op = second_moment_generator(&m, &nmat, SamplingRate(rate));
        let eye = DMatrix::<f64>::identity(d, d);
        let full = kron(&eye, &m)
            + kron(&m, &eye)
            + (kron(&nmat, &nmat) - DMatrix::identity(d * d, d * d)) * rate;
        // A symmetric test matrix, its vech, and both images.
        let x = DMatrix::from_fn(d, d, |i, j| 1.0 + (i + j) as f64 * 0.5 + (i * j) as f64);
        let mut vech = DVector::zeros(triangle_len(d));
        for j in 0..d {
            for i in 0..=j {
                vech[upper_index(i, j)] = x[(i, j)];
            }
        }
        let image_vech = &op * &vech;
        let image_full = &full * DVector::from_column_slice(x.as_slice());
        for j in 0..d {
            for i in 0..=j {
                let want = image_full[j * d + i];
                assert!(
                    (image_vech[upper_index(i, j)] - want).abs() < 1e-12,
                    "({i},{j})"
                );
            }
        }
    }
}
