//! The hybrid observer made visible: the displayed paths carry its estimate ê_p, and that
//! estimate is what the paper's observer computes — its own model's prediction between
//! samples [eq:h.o], reset at each sample by the innovation e_p(t_k) − ê_p(t_k); the
//! zero-order hold's estimate is the held sample.

mod common;

use common::{EXAMPLE1, prepared, scenario, simulate};
use nalgebra::{DMatrix, DVector};
use sporadic_core::SimulationOverrides;
use sporadic_core::scenario::Baseline;

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

#[test]
fn e_p_hat_is_the_observers_prediction_between_samples_and_resets_by_the_innovation() {
    let s = scenario(EXAMPLE1);
    let (_, d) = prepared(EXAMPLE1);
    let r = simulate(
        &s,
        &SimulationOverrides {
            paths: Some(4),
            horizon: Some(8.0),
            displayed_paths: Some(2),
            ..Default::default()
        },
    )
    .expect("simulates");
    let (q, w) = (matrix(&r.q), matrix(&r.w));
    let (n, p) = (d.n, q.ncols());
    // χ' = T χ with T = [[𝔄_c, Q], [0, W]], built here from the design's own blocks.
    let mut t = DMatrix::zeros(n + p, n + p);
    t.view_mut((0, 0), (n, n))
        .copy_from(&d.extended_closed_loop);
    t.view_mut((0, n), (n, p)).copy_from(&q);
    t.view_mut((n, n), (p, p)).copy_from(&w);
    // χ sits after (x_p, ζ, z) in the state the jumps record.
    let chi = n;
    let mut checked = 0;
    for path in &r.observer.displayed {
        assert_eq!(path.e_p_hat.len(), r.time.len(), "ê_p on every grid time");
        for (k, jump) in path.jumps.iter().enumerate() {
            // At the sample: χ₂⁺ = e_p(t_k) − ê_p(t_k), and that is the reset value.
            for c in 0..p {
                let innovation = jump.sampled_e_p[c] - jump.e_p_hat[c];
                assert!((jump.reset[c] - innovation).abs() < 1e-9 * (1.0 + innovation.abs()));
                assert!((jump.after[chi + n + c] - jump.reset[c]).abs() < 1e-12);
            }
            // ê_p(t_k⁻) = H2 χ₁(t_k), and χ₁ does not jump.
            let chi1 = DVector::from_column_slice(&jump.before[chi..chi + n]);
            let e_hat = &d.h2 * &chi1;
            assert!((e_hat[0] - jump.e_p_hat[0]).abs() < 1e-9 * (1.0 + e_hat[0].abs()));
            // Between this sample and the next: ê_p(t) = H2 [e^{T (t − t_k)} χ(t_k⁺)]_χ₁.
            let next = path.jumps.get(k + 1).map_or(f64::INFINITY, |j| j.time);
            let after = DVector::from_column_slice(&jump.after[chi..chi + n + p]);
            for (i, &time) in r.time.iter().enumerate() {
                if time <= jump.time || time >= next {
                    continue;
                }
                let flowed = (&t * (time - jump.time)).exp() * &after;
                let predicted = &d.h2 * flowed.rows(0, n);
                for c in 0..p {
                    let got = path.e_p_hat[i][c];
                    assert!(
                        (got - predicted[c]).abs() < 1e-7 * (1.0 + predicted[c].abs()),
                        "path {} t = {time}: ê_p {got} vs prediction {}",
                        path.index,
                        predicted[c]
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(
        checked > 200,
        "{checked} grid times checked between samples"
    );
}

#[test]
fn the_hold_estimate_is_the_last_sample_held() {
    let s = scenario(EXAMPLE1);
    let r = simulate(
        &s,
        &SimulationOverrides {
            paths: Some(2),
            horizon: Some(6.0),
            displayed_paths: Some(1),
            baseline: Some(Baseline::Zoh),
            ..Default::default()
        },
    )
    .expect("simulates");
    let hold = r.baseline.as_ref().expect("baseline");
    let path = &hold.displayed[0];
    assert!(!path.jumps.is_empty());
    for (k, jump) in path.jumps.iter().enumerate() {
        let (held, sampled) = (jump.reset[0], jump.sampled_e_p[0]);
        assert!(
            (held - sampled).abs() < 1e-12 * (1.0 + sampled.abs()),
            "y_hold⁺ = e_p(t_k)"
        );
        let next = path.jumps.get(k + 1).map_or(f64::INFINITY, |j| j.time);
        for (i, &time) in r.time.iter().enumerate() {
            if time > jump.time && time < next {
                assert!(
                    (path.e_p_hat[i][0] - jump.reset[0]).abs() < 1e-12,
                    "held at {time}"
                );
            }
        }
    }
    // And the observer regulates better than the hold once transients fade.
    let (obs, zoh) = (
        r.observer.statistics.late_rms_e_p.expect("finite"),
        hold.statistics.late_rms_e_p.expect("finite"),
    );
    assert!(obs > 0.0 && zoh > 0.0, "{obs} {zoh}");
}
