//! Synthesis benchmarks on the paper's Example 1 (n = 8, p = 1):
//!
//!     cargo bench -p sporadic-core --bench synthesis
//!
//! `lmi_solve` is one SDP of LMI (23) (clarabel + the eigenvalue check of its point), as
//! `synth` solves it; `lmi_probe` the same LMI as a search's probe (the dense interior-point
//! method of `ipm.rs`, stopped at its first certifying iterate);
//! `slow/lmi_solve_two_output` the same for the `two-output` preset (n = 18, p = 2);
//! `synthesize` adds assembling the LMI and the exact verification; `max_decay` is γ_max at
//! λ = 2; `curve_25` is the 25-point λ(γ) curve for γ in [0.02, 0.12] on 1 and 2 threads.
//! benches/cvxpy_reference.py times the same work with CVXPY + Clarabel for the ratio.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use sporadic_core::CancelToken;
use sporadic_core::design::design;
use sporadic_core::lmi::ObserverLmi;
use sporadic_core::scenario::Scenario;
use sporadic_core::synthesis::{DecayGrid, curve, max_decay, synthesize};
use sporadic_core::{DecayRate, SamplingRate};

const EXAMPLE1: &str = include_str!("../../../assets/presets/example1.json");
const TWO_OUTPUT: &str = include_str!("../../../assets/presets/two-output.json");

fn benches(c: &mut Criterion) {
    let (_, model) = Scenario::from_json(EXAMPLE1).expect("preset");
    let d = design(&model).expect("design");
    let lmi = ObserverLmi::new(&d);
    let margin = model.margin;
    c.bench_function("lmi_solve", |b| {
        b.iter(|| {
            black_box(
                lmi.solve(SamplingRate(2.0), DecayRate(0.1), margin)
                    .expect("solve"),
            )
        })
    });
    // The same LMI as a search's probe: the dense interior-point method of `ipm.rs`.
    c.bench_function("lmi_probe", |b| {
        b.iter(|| {
            black_box(
                lmi.probe(SamplingRate(2.0), DecayRate(0.1), margin)
                    .expect("probe"),
            )
        })
    });
    c.bench_function("synthesize", |b| {
        b.iter(|| {
            black_box(synthesize(&d, SamplingRate(2.0), DecayRate(0.1), margin).expect("synth"))
        })
    });
    // The n = 18, p = 2 LMI at the preset's (λ, γ) = (6, 0.05).
    let (_, two) = Scenario::from_json(TWO_OUTPUT).expect("preset");
    let d2 = design(&two).expect("design");
    let lmi2 = ObserverLmi::new(&d2);
    let mut group = c.benchmark_group("slow");
    group.sample_size(20);
    group.bench_function("lmi_solve_two_output", |b| {
        b.iter(|| {
            black_box(
                lmi2.solve(SamplingRate(6.0), DecayRate(0.05), two.margin)
                    .expect("solve"),
            )
        })
    });
    group.finish();
    let mut group = c.benchmark_group("slow");
    group.sample_size(10);
    group.bench_function("max_decay_lambda_2", |b| {
        b.iter(|| {
            black_box(
                max_decay(
                    &d,
                    SamplingRate(2.0),
                    margin,
                    &CancelToken::new(),
                    &mut |_| {},
                )
                .expect("max decay"),
            )
        })
    });
    let grid = DecayGrid {
        from: 0.02,
        to: 0.12,
        points: 25,
    };
    for threads in [1, 2] {
        group.bench_function(format!("curve_25_threads_{threads}"), |b| {
            b.iter(|| {
                black_box(
                    curve(&d, grid, margin, threads, &CancelToken::new(), &mut |_| {})
                        .expect("curve"),
                )
            })
        });
    }
    group.finish();
}

criterion_group!(synthesis, benches);
criterion_main!(synthesis);
