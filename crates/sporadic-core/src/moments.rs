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
    let width = dim + usize::from(offset.is_some());
    if !giant_steps_pay(width, steps + 1, readouts.len()) {
        return Ok(readouts_step_by_step(
            &propagator,
            offset.as_ref(),
            x,
            readouts,
            steps,
        ));
    }
    // The affine step x ↦ Ψx + c as one linear map on z = (x, 1) when there is an input.
    let (psi, z0) = match &offset {
        None => (propagator, x),
        Some(c) => {
            let mut psi = DMatrix::zeros(dim + 1, dim + 1);
            psi.view_mut((0, 0), (dim, dim)).copy_from(&propagator);
            psi.view_mut((0, dim), (dim, 1)).copy_from(c);
            psi[(dim, dim)] = 1.0;
            let mut z = DVector::zeros(dim + 1);
            z.rows_mut(0, dim).copy_from(&x);
            z[dim] = 1.0;
            (psi, z)
        }
    };
    let mut giant = psi.clone();
    for _ in 0..BABY_STEPS.trailing_zeros() {
        giant = &giant * &giant;
    }
    if giant.iter().any(|v| !v.is_finite()) {
        // Ψ^B itself overflows (a loop that grows by more than e^700 in B steps): step by
        // step, the readouts stay finite as long as the moments do.
        let (propagator, offset) = match offset {
            None => (psi, None),
            Some(_) => (
                psi.view((0, 0), (dim, dim)).into_owned(),
                Some(psi.view((0, dim), (dim, 1)).column(0).into_owned()),
            ),
        };
        let x = z0.rows(0, dim).into_owned();
        return Ok(readouts_step_by_step(
            &propagator,
            offset.as_ref(),
            x,
            readouts,
            steps,
        ));
    }
    Ok(readouts_baby_step_giant_step(
        &psi, &giant, &z0, dim, readouts, steps,
    ))
}

/// Whether baby and giant steps cost fewer operations than a product by Ψ at every grid time
/// (`width` × `width`): six squarings of Ψ (6 width³), B baby steps, and per readout one
/// giant step and B dot products every B times. For Example 1's full state (width 153) from
/// about 1000 grid times on, for χ̃ alone (45) from about 350.
fn giant_steps_pay(width: usize, times: usize, readouts: usize) -> bool {
    let (w, t, r, b) = (
        width as f64,
        times as f64,
        readouts as f64,
        BABY_STEPS as f64,
    );
    let giant = 6.0 * w * w * w + b * w * w + r * (t / b).ceil() * (w * w + b * w);
    let stepped = t * (w * w + r * w);
    times >= 2 * BABY_STEPS && giant < stepped
}

/// x · 2^e, exact unless the result over- or underflows (in steps that cannot overflow 2^e).
fn times_power_of_two(mut x: f64, mut e: i32) -> f64 {
    while e != 0 && x != 0.0 && x.is_finite() {
        let step = e.clamp(-1000, 1000);
        x *= 2f64.powi(step);
        e -= step;
    }
    x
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
/// ⟨r, Ψ^k z₀⟩ = ⟨(Ψ^B)ᵀʲ r, Ψ^i z₀⟩, given `giant` = Ψ^B. B baby steps Ψ^i z₀ and per
/// readout steps/B giant steps (Ψ^B)ᵀ u: at long horizons about a fifth of the products of
/// stepping every grid time (a 2000 × 6000 Monte-Carlo of Example 1 spent 6 % of its time in
/// those). The readouts are those of the step-by-step recursion but for rounding (the same
/// matrices, multiplied in another order). u is kept scaled to a largest entry in [1/2, 1)
/// by powers of two (exact), its exponent applied to the dot products: u alone may leave the
/// range of doubles (a growing loop, a small initial state) before the readouts do. `r`
/// reads the first `dim` of z's coordinates.
fn readouts_baby_step_giant_step(
    psi: &DMatrix<f64>,
    giant: &DMatrix<f64>,
    z0: &DVector<f64>,
    dim: usize,
    readouts: &[DVector<f64>],
    steps: usize,
) -> Vec<Vec<f64>> {
    let width = z0.len();
    let mut baby = DMatrix::zeros(width, BABY_STEPS);
    baby.set_column(0, z0);
    for i in 1..BABY_STEPS {
        let next = psi * baby.column(i - 1);
        baby.set_column(i, &next);
    }
    let times = steps + 1;
    readouts
        .iter()
        .map(|r| {
            let mut u = DVector::zeros(width);
            u.rows_mut(0, dim).copy_from(r);
            let mut exponent = 0i32;
            let mut series = Vec::with_capacity(times);
            while series.len() < times {
                let block = baby.tr_mul(&u);
                let take = BABY_STEPS.min(times - series.len());
                series.extend(
                    block
                        .iter()
                        .take(take)
                        .map(|&v| times_power_of_two(v, exponent)),
                );
                if series.len() < times {
                    u = giant.tr_mul(&u);
                    let largest = u.amax();
                    if largest.is_finite() && largest > 0.0 {
                        // largest = f·2^e with f in [1/2, 1), from its bits (no libm).
                        let e = ((largest.to_bits() >> 52) & 0x7ff) as i32 - 1022;
                        u.iter_mut().for_each(|v| *v = times_power_of_two(*v, -e));
                        exponent = exponent.saturating_add(e);
                    }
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

    /// vech(x₀x₀ᵀ), with a trailing 1 when `augmented`.
    fn vech_outer(x0: &DVector<f64>, augmented: bool) -> DVector<f64> {
        let d = x0.len();
        let dim = triangle_len(d);
        let mut x = DVector::zeros(dim + usize::from(augmented));
        for j in 0..d {
            for i in 0..=j {
                x[upper_index(i, j)] = x0[i] * x0[j];
            }
        }
        if augmented {
            x[dim] = 1.0;
        }
        x
    }

    /// ⟨r, vech X(t_k)⟩ from e^{t_k 𝓛} itself (Van Loan's block for an input).
    #[allow(clippy::too_many_arguments)]
    fn readout_by_the_exponential(
        op: &DMatrix<f64>,
        input: Option<&DVector<f64>>,
        x0: &DVector<f64>,
        r: &DVector<f64>,
        t: f64,
    ) -> f64 {
        let dim = op.nrows();
        let x = vech_outer(x0, true);
        let mut big = DMatrix::zeros(dim + 1, dim + 1);
        big.view_mut((0, 0), (dim, dim)).copy_from(&(op * t));
        if let Some(b) = input {
            big.view_mut((0, dim), (dim, 1)).copy_from(&(b * t));
        }
        let at = expm(&big).expect("expm") * &x;
        r.dot(&at.rows(0, dim))
    }

    /// Grid times at the edges of the baby-step blocks and far into the horizon.
    const CHECKED_TIMES: [usize; 16] = [
        0, 1, 63, 64, 65, 127, 128, 129, 191, 192, 300, 500, 1000, 2047, 2999, 3000,
    ];

    /// The second moment read at every grid time by baby and giant steps agrees with
    /// e^{𝓛 t_k} applied directly at the edges of the giant steps' blocks and thousands of
    /// steps in: a fast-decaying flow with a constant input (its transient gone after a
    /// few hundred steps, the input's response then), a slowly decaying one without input
    /// (the initial state's part read at every checked time), and up to 127 grid times the
    /// step-by-step recursion.
    #[test]
    fn readouts_by_giant_steps_agree_with_the_exponential_at_every_time() {
        let d = 4;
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
        let readouts = [
            quadratic_readout(&DMatrix::identity(d, d)),
            quadratic_readout(&DMatrix::from_fn(1, d, |_, j| j as f64 - 1.0)),
        ];
        let (step, steps) = (0.01, 3000);
        let fast = DMatrix::from_fn(d, d, |i, j| {
            ((i * 5 + j * 3) % 7) as f64 * 0.3 - 0.9 + if i == j { -1.5 } else { 0.0 }
        });
        let input = DVector::from_fn(dim, |i, _| 0.05 * (i % 3) as f64);
        // A slow flow: 𝓛's abscissa about −0.1, the initial state's part e^{−0.1 t} ≥ 0.05
        // at t = 30.
        let slow = DMatrix::from_fn(d, d, |i, j| {
            if i == j {
                1.2 - 0.1 * i as f64
            } else if j == i + 1 {
                0.3
            } else {
                0.0
            }
        });
        for (flow, input) in [(&fast, Some(&input)), (&slow, None)] {
            assert!(giant_steps_pay(dim + 1, steps + 1, readouts.len()));
            let got = second_moment_readouts(flow, &jump, rate, &x0, input, &readouts, step, steps)
                .expect("readouts");
            let op = second_moment_generator(flow, &jump, rate);
            for k in CHECKED_TIMES {
                for (series, r) in got.iter().zip(&readouts) {
                    let want = readout_by_the_exponential(&op, input, &x0, r, k as f64 * step);
                    assert!(
                        (series[k] - want).abs() <= 1e-12 * want.abs().max(1e-3),
                        "k = {k}: {} against {want}",
                        series[k]
                    );
                }
            }
            assert!(got.iter().all(|s| s.len() == steps + 1));
            // 127 grid times step by step, 128 by giant steps: the same numbers but for
            // rounding.
            let stepped =
                second_moment_readouts(flow, &jump, rate, &x0, input, &readouts, step, 126)
                    .expect("readouts");
            let giant = second_moment_readouts(flow, &jump, rate, &x0, input, &readouts, step, 127)
                .expect("readouts");
            for (a, b) in giant.iter().zip(&stepped) {
                assert_eq!((a.len(), b.len()), (128, 127));
                for (k, (u, v)) in a.iter().zip(b).enumerate() {
                    assert!((u - v).abs() <= 1e-13 * v.abs(), "k = {k}: {u} against {v}");
                }
            }
        }
    }

    /// E‖x‖² of x' = F x with jumps x ↦ x/2 at rate 1, on the grid h = 0.01 from x₀: by
    /// [`second_moment_readouts`] and by the step-by-step recursion.
    fn trace_readouts_both_ways(
        flow: &DMatrix<f64>,
        x0: &DVector<f64>,
        steps: usize,
    ) -> (Vec<f64>, Vec<f64>) {
        let d = flow.nrows();
        let jump = DMatrix::identity(d, d) * 0.5;
        let (rate, step) = (SamplingRate(1.0), 0.01);
        let readouts = [quadratic_readout(&DMatrix::identity(d, d))];
        let mut got = second_moment_readouts(flow, &jump, rate, x0, None, &readouts, step, steps)
            .expect("readouts");
        let op = second_moment_generator(flow, &jump, rate);
        let propagator = expm(&(op * step)).expect("expm");
        let mut stepped =
            readouts_step_by_step(&propagator, None, vech_outer(x0, false), &readouts, steps);
        (got.swap_remove(0), stepped.swap_remove(0))
    }

    /// A growing loop from a small initial state: the readouts leave the range of doubles
    /// where the step-by-step recursion's do (within a grid time), not earlier, because the
    /// giant steps' vector is kept scaled; before that they agree with it.
    #[test]
    fn readouts_by_giant_steps_overflow_where_the_moments_do() {
        let d = 3;
        let flow = DMatrix::from_fn(d, d, |i, j| {
            if i == j {
                40.0 - 3.0 * i as f64
            } else if j == i + 1 {
                1.0
            } else {
                0.0
            }
        });
        let (got, stepped) = trace_readouts_both_ways(&flow, &DVector::from_element(d, 1e-3), 1200);
        let first_infinite = |s: &[f64]| s.iter().position(|v| !v.is_finite());
        let (a, b) = (first_infinite(&got), first_infinite(&stepped));
        let (Some(a), Some(b)) = (a, b) else {
            panic!("both overflow within the horizon: {a:?}, {b:?}");
        };
        assert!(a.abs_diff(b) <= 1 && b > 2 * BABY_STEPS, "{a} against {b}");
        for k in 0..a.min(b) {
            let (u, v) = (got[k], stepped[k]);
            assert!((u - v).abs() <= 1e-11 * v.abs(), "k = {k}: {u} against {v}");
        }
    }

    /// A loop that grows past e^700 within one giant step (Ψ^64 overflows) is read step by
    /// step: the same numbers as the recursion, bit for bit.
    #[test]
    fn readouts_of_a_loop_whose_giant_step_overflows_are_stepped() {
        let d = 2;
        let flow = DMatrix::from_row_slice(d, d, &[700.0, 1.0, 0.0, 650.0]);
        let steps = 400;
        let (got, stepped) =
            trace_readouts_both_ways(&flow, &DVector::from_element(d, 1e-150), steps);
        let bits = |s: &[f64]| s.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got), bits(&stepped));
        assert!(got[60].is_finite() && !got[steps].is_finite());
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
