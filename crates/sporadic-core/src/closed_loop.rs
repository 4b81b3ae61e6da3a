//! The closed loop in the original coordinates (docs/math.md §8), shared by the exact moments
//! and the Monte-Carlo: state s = (x_p, ζ, z, χ₁, χ₂, w), linear flow s' = F_cl s between
//! samples and linear jump s⁺ = J s at each sample, plus the linear read-outs
//! e_p = C_p x_p − F_p w, u and χ̃ (the error coordinates of docs/math.md §5).
//!
//! The hybrid observer can be replaced by the zero-order-hold baseline: the internal model is
//! then fed ê_p = e_p(t_k), the last sample held, with state s = (x_p, ζ, z, y_hold, w).

use std::ops::Range;

use nalgebra::{DMatrix, DVector};

use crate::design::Design;
use crate::error::{CoreError, Result};
use crate::scenario::Plant;

/// Which regulator front end feeds the internal model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrontEnd {
    /// The paper's hybrid observer: ê_p = H χ.
    Observer,
    /// ê_p = e_p(t_k) held until the next sample.
    ZeroOrderHold,
}

/// Where each part of the state sits.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateLayout {
    pub x_p: Range<usize>,
    pub zeta: Range<usize>,
    pub z: Range<usize>,
    /// χ₁ (n) for the observer; empty for the hold.
    pub chi1: Range<usize>,
    /// χ₂ (p) for the observer; the held sample y_hold (p) for the hold.
    pub chi2: Range<usize>,
    pub w: Range<usize>,
    pub dim: usize,
}

/// F_cl, J and the read-outs of one closed loop.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    pub layout: StateLayout,
    /// F_cl: s' = F_cl s between samples.
    pub flow: DMatrix<f64>,
    /// J: s⁺ = J s at a sample; a noise sample v on the measured y_p adds v to the sampled
    /// components (`layout.chi2`).
    pub jump: DMatrix<f64>,
    /// e_p = C_p x_p − F_p w (p × dim), with the *true* plant's C_p.
    pub error_output: DMatrix<f64>,
    /// u = C_ζ ζ + D_ζ K z (m × dim).
    pub input_output: DMatrix<f64>,
    /// The front end's estimate of e_p that drives the internal model (p × dim): ê_p = H χ =
    /// H2 χ₁ for the observer [eq:h.o], the held sample y_hold for the zero-order hold.
    pub estimate_output: DMatrix<f64>,
    /// χ̃ = (x̃_α − χ₁, χ₂ − H2 χ̃₁) as a linear map of s ((n+p) × dim); observer only.
    pub chi_tilde: Option<DMatrix<f64>>,
    /// x̃_α = (x_M − X_M w, z − Z w) (n × dim), when Property 1 holds.
    pub x_alpha_tilde: Option<DMatrix<f64>>,
}

fn ranges(sizes: &[usize]) -> (Vec<Range<usize>>, usize) {
    let mut out = Vec::with_capacity(sizes.len());
    let mut at = 0;
    for &s in sizes {
        out.push(at..at + s);
        at += s;
    }
    (out, at)
}

fn put(m: &mut DMatrix<f64>, rows: &Range<usize>, cols: &Range<usize>, block: &DMatrix<f64>) {
    let mut view = m.view_mut((rows.start, cols.start), (rows.len(), cols.len()));
    view += block;
}

/// Builds the closed loop of `design` with observer (Q, W) (ignored for the hold) around
/// `plant` (the design model, or a "true" plant of the same dimensions for robustness runs).
pub fn closed_loop(
    design: &Design,
    observer: Option<(&DMatrix<f64>, &DMatrix<f64>)>,
    plant: &Plant,
    front_end: FrontEnd,
) -> Result<ClosedLoop> {
    let d = &design.dims;
    if plant.a.shape() != design.plant.a.shape()
        || plant.b.shape() != design.plant.b.shape()
        || plant.e.shape() != design.plant.e.shape()
        || plant.c.shape() != design.plant.c.shape()
        || plant.f.shape() != design.plant.f.shape()
    {
        return Err(CoreError::Shape {
            field: "simulation.true_plant".into(),
            expected: "the dimensions of plant".into(),
            got: "other dimensions".into(),
        });
    }
    let (n, p) = (design.n, d.outputs);
    let (nzeta, nz) = (design.stabilizer_states(), design.internal_model_states());
    let n_chi1 = if front_end == FrontEnd::Observer {
        n
    } else {
        0
    };
    let (r, dim) = ranges(&[d.plant_states, nzeta, nz, n_chi1, p, d.exosystem_states]);
    let layout = StateLayout {
        x_p: r[0].clone(),
        zeta: r[1].clone(),
        z: r[2].clone(),
        chi1: r[3].clone(),
        chi2: r[4].clone(),
        w: r[5].clone(),
        dim,
    };
    let lay = &layout;
    let st = &design.stabilizer;
    let im = &design.internal_model;
    let mut flow = DMatrix::zeros(dim, dim);
    // x_p' = A_p x_p + B_p (C_ζ ζ + D_ζ K z) + E_p w
    put(&mut flow, &lay.x_p, &lay.x_p, &plant.a);
    put(&mut flow, &lay.x_p, &lay.zeta, &(&plant.b * &st.c));
    put(&mut flow, &lay.x_p, &lay.z, &(&plant.b * &st.d * &im.k));
    put(&mut flow, &lay.x_p, &lay.w, &plant.e);
    // ζ' = A_ζ ζ + B_ζ K z
    put(&mut flow, &lay.zeta, &lay.zeta, &st.a);
    put(&mut flow, &lay.zeta, &lay.z, &(&st.b * &im.k));
    // z' = G1 z + G2 ê_p
    put(&mut flow, &lay.z, &lay.z, &im.g1);
    let mut jump = DMatrix::identity(dim, dim);
    match front_end {
        FrontEnd::Observer => {
            let Some((q, w)) = observer else {
                return Err(CoreError::Design(
                    "the observer closed loop needs (Q, W)".into(),
                ));
            };
            design.check_observer(q, w)?;
            // ê_p = H χ = H2 χ₁
            put(&mut flow, &lay.z, &lay.chi1, &(&im.g2 * &design.h2));
            // χ' = T χ, T = [[𝔄_c, Q], [0, W]]
            put(
                &mut flow,
                &lay.chi1,
                &lay.chi1,
                &design.extended_closed_loop,
            );
            put(&mut flow, &lay.chi1, &lay.chi2, q);
            put(&mut flow, &lay.chi2, &lay.chi2, w);
            // χ₂⁺ = −H2 χ₁ + e_p(t_k) (+ noise): the χ₂ rows of J are replaced.
            jump.view_mut((lay.chi2.start, 0), (p, dim)).fill(0.0);
            put(&mut jump, &lay.chi2, &lay.chi1, &-&design.h2);
        }
        FrontEnd::ZeroOrderHold => {
            // ê_p = y_hold, held between samples; y_hold⁺ = e_p(t_k) (+ noise).
            put(&mut flow, &lay.z, &lay.chi2, &im.g2);
            jump.view_mut((lay.chi2.start, 0), (p, dim)).fill(0.0);
        }
    }
    put(&mut jump, &lay.chi2, &lay.x_p, &plant.c);
    put(&mut jump, &lay.chi2, &lay.w, &-&plant.f);
    // w' = S w
    put(&mut flow, &lay.w, &lay.w, &design.exosystem);

    let mut error_output = DMatrix::zeros(p, dim);
    put(&mut error_output, &(0..p), &lay.x_p, &plant.c);
    put(&mut error_output, &(0..p), &lay.w, &-&plant.f);
    let m = d.inputs;
    let mut input_output = DMatrix::zeros(m, dim);
    put(&mut input_output, &(0..m), &lay.zeta, &st.c);
    put(&mut input_output, &(0..m), &lay.z, &(&st.d * &im.k));

    let mut estimate_output = DMatrix::zeros(p, dim);
    match front_end {
        FrontEnd::Observer => put(&mut estimate_output, &(0..p), &lay.chi1, &design.h2),
        FrontEnd::ZeroOrderHold => put(
            &mut estimate_output,
            &(0..p),
            &lay.chi2,
            &DMatrix::identity(p, p),
        ),
    }

    let x_alpha_tilde = design.property1.as_ref().map(|p1| {
        // x̃_α = (x_p, ζ, z) − [X_M; Z] w
        let mut t = DMatrix::zeros(n, dim);
        let np_zeta = d.plant_states + nzeta;
        t.view_mut((0, 0), (n, n)).fill_with_identity();
        put(&mut t, &(0..np_zeta), &lay.w, &-&p1.x_m);
        put(&mut t, &(np_zeta..n), &lay.w, &-&p1.z);
        t
    });
    let chi_tilde = match (front_end, &x_alpha_tilde) {
        (FrontEnd::Observer, Some(xa)) => {
            let mut t = DMatrix::zeros(n + p, dim);
            // χ̃₁ = x̃_α − χ₁
            let mut chi1 = xa.clone();
            put(&mut chi1, &(0..n), &lay.chi1, &-DMatrix::identity(n, n));
            // χ̃₂ = χ₂ − H2 χ̃₁
            let mut chi2 = -(&design.h2 * &chi1);
            put(&mut chi2, &(0..p), &lay.chi2, &DMatrix::identity(p, p));
            t.view_mut((0, 0), (n, dim)).copy_from(&chi1);
            t.view_mut((n, 0), (p, dim)).copy_from(&chi2);
            Some(t)
        }
        _ => None,
    };
    Ok(ClosedLoop {
        layout,
        flow,
        jump,
        error_output,
        input_output,
        estimate_output,
        chi_tilde,
        x_alpha_tilde,
    })
}

impl ClosedLoop {
    /// The initial state: x_p and w as given, ζ, z, χ (or the hold) at 0.
    pub fn initial_state(&self, x_p: &DVector<f64>, w: &DVector<f64>) -> DVector<f64> {
        let mut s = DVector::zeros(self.layout.dim);
        s.rows_mut(self.layout.x_p.start, self.layout.x_p.len())
            .copy_from(x_p);
        s.rows_mut(self.layout.w.start, self.layout.w.len())
            .copy_from(w);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn published() -> (Design, DMatrix<f64>, DMatrix<f64>) {
        let (_, m) = Scenario::from_json(include_str!(
            "../../../assets/presets/example1-published.json"
        ))
        .expect("preset");
        let d = crate::design::design(&m).expect("design");
        let (q, w) = m.observer.expect("published observer");
        (d, q, w)
    }

    #[test]
    fn observer_loop_has_t_between_samples_and_the_paper_reset_at_samples() {
        let (d, q, w) = published();
        let cl = closed_loop(&d, Some((&q, &w)), &d.plant, FrontEnd::Observer).expect("loop");
        let lay = &cl.layout;
        assert_eq!(lay.dim, 2 + 4 + 2 + d.n + 1 + 2);
        let block = |m: &DMatrix<f64>, r: &Range<usize>, c: &Range<usize>| {
            m.view((r.start, c.start), (r.len(), c.len())).into_owned()
        };
        // χ' = T χ with T = [[𝔄_c, Q], [0, W]] [eq:eq45].
        assert_eq!(
            block(&cl.flow, &lay.chi1, &lay.chi1),
            d.extended_closed_loop
        );
        assert_eq!(block(&cl.flow, &lay.chi1, &lay.chi2), q);
        assert_eq!(block(&cl.flow, &lay.chi2, &lay.chi2), w);
        // χ⁺ = L1 χ + L2 e_p: χ₁ kept, χ₂ replaced by e_p − H2 χ₁; nothing else jumps.
        let i = DMatrix::<f64>::identity(lay.dim, lay.dim);
        for r in (0..lay.dim).filter(|r| !lay.chi2.contains(r)) {
            assert_eq!(cl.jump.row(r), i.row(r), "row {r}");
        }
        assert_eq!(block(&cl.jump, &lay.chi2, &lay.chi1), -&d.h2);
        assert_eq!(block(&cl.jump, &lay.chi2, &lay.x_p), d.plant.c);
        assert_eq!(block(&cl.jump, &lay.chi2, &lay.w), -&d.plant.f);
        assert_eq!(block(&cl.jump, &lay.chi2, &lay.chi2), DMatrix::zeros(1, 1));
    }

    #[test]
    fn zero_order_hold_feeds_the_held_sample_and_only_the_hold_jumps() {
        let (d, _, _) = published();
        let cl = closed_loop(&d, None, &d.plant, FrontEnd::ZeroOrderHold).expect("loop");
        let lay = &cl.layout;
        assert!(lay.chi1.is_empty() && lay.chi2.len() == 1);
        // The hold does not flow; the internal model reads it through G2.
        assert!(cl.flow.row(lay.chi2.start).iter().all(|v| *v == 0.0));
        let g2 = cl
            .flow
            .view((lay.z.start, lay.chi2.start), (lay.z.len(), 1));
        assert_eq!(g2.into_owned(), d.internal_model.g2);
        // At a sample the hold becomes e_p = C_p x_p − F_p w.
        let e_p_row = cl.jump.row(lay.chi2.start).into_owned();
        assert_eq!(e_p_row, cl.error_output.row(0).into_owned());
    }

    #[test]
    fn chi_tilde_vanishes_on_the_steady_state_with_a_perfect_estimate() {
        // On x_α = Π w with χ₁ = x̃_α = 0 and χ₂ = 0, every error coordinate is zero.
        let (d, q, w) = published();
        let cl = closed_loop(&d, Some((&q, &w)), &d.plant, FrontEnd::Observer).expect("loop");
        let p1 = d.property1.as_ref().expect("Property 1");
        let lay = &cl.layout;
        let w0 = DVector::from_vec(vec![0.3, -1.2]);
        let mut s = DVector::zeros(lay.dim);
        let x_m = &p1.x_m * &w0;
        let z = &p1.z * &w0;
        s.rows_mut(0, x_m.len()).copy_from(&x_m);
        s.rows_mut(lay.z.start, lay.z.len()).copy_from(&z);
        s.rows_mut(lay.w.start, lay.w.len()).copy_from(&w0);
        let chi = cl.chi_tilde.as_ref().expect("χ̃") * &s;
        assert!(chi.amax() < 1e-12, "{chi}");
        assert!(
            (&cl.error_output * &s).amax() < 1e-12,
            "e_p = 0 on the manifold"
        );
    }
}
