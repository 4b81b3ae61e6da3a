//! Monte-Carlo throughput on the paper's Example 1 (19-dimensional state), λ = 2,
//! h = 0.01 s, 20 s horizon:
//!
//!     cargo bench -p sporadic-core --bench simulation
//!
//! `engine_threads_T` is the exact path propagation with its e_p, E‖χ̃‖² and E‖x̃‖² records
//! (reported in path-steps per second); `simulate_job` is the whole job (events, engine,
//! statistics and quantiles, exact moments); `statistics` is the per-time mean, standard
//! error and quantiles of e_p alone. benches/numpy_simulation.py does the same
//! propagation in NumPy for the ratio.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sporadic_core::CancelToken;
use sporadic_core::SimulationOverrides;
use sporadic_core::closed_loop::{FrontEnd, closed_loop};
use sporadic_core::engine::statistics::statistics;
use sporadic_core::engine::{EngineRequest, run_engine};
use sporadic_core::job::{Job, JobOutput, prepare, run};
use sporadic_core::sampling::SamplingProcess;
use sporadic_core::sampling::{EventLimits, draw_events};
use sporadic_core::scenario::Scenario;

const EXAMPLE1: &str = include_str!("../../../assets/presets/example1-published.json");

fn benches(c: &mut Criterion) {
    let (scenario, model) = Scenario::from_json(EXAMPLE1).expect("preset");
    let design = prepare(&model).expect("design");
    let (q, w) = model.observer.clone().expect("observer");
    let cl = closed_loop(&design, Some((&q, &w)), &design.plant, FrontEnd::Observer).expect("loop");
    let s0 = cl.initial_state(
        &nalgebra::DVector::zeros(2),
        &nalgebra::DVector::from_vec(vec![0.0, 1.0]),
    );
    let (paths, steps, h) = (1024, 2000, 0.01);
    let unbounded = EventLimits {
        total: usize::MAX,
        per_step: usize::MAX,
        step: 0.01,
    };
    let events = draw_events(
        &SamplingProcess::Poisson { rate: 2.0 },
        20.0,
        0.0,
        1,
        paths,
        1,
        &unbounded,
    )
    .expect("no caps");
    let tchi = cl.chi_tilde.clone().expect("χ̃");
    let talpha = cl.x_alpha_tilde.clone().expect("x̃_α");
    let req = EngineRequest {
        closed_loop: &cl,
        initial_state: s0,
        horizon: 20.0,
        step: h,
        steps,
        paths,
        events: &events,
        displayed: 0,
        squared_norms: vec![("chi_tilde", tchi), ("x_alpha_tilde", talpha)],
    };
    let mut group = c.benchmark_group("monte_carlo");
    group.sample_size(10);
    group.throughput(Throughput::Elements((paths * steps) as u64));
    for threads in [1, 2] {
        group.bench_function(format!("engine_threads_{threads}"), |b| {
            b.iter(|| {
                black_box(
                    run_engine(&req, threads, &CancelToken::new(), &mut |_| {}, "bench")
                        .expect("runs"),
                )
            })
        });
    }
    // The per-time statistics of the engine's e_p (mean, standard error, quantiles): the
    // part of a Monte-Carlo the browser's main thread does after the workers.
    let output = run_engine(&req, 1, &CancelToken::new(), &mut |_| {}, "bench").expect("runs");
    group.bench_function("statistics", |b| {
        b.iter(|| black_box(statistics(&output.e_p)))
    });
    let job = Job::Simulate {
        scenario,
        overrides: SimulationOverrides {
            paths: Some(paths),
            threads: Some(2),
            ..Default::default()
        },
    };
    group.bench_function("simulate_job_threads_2", |b| {
        b.iter(|| {
            black_box(
                match run(&job, &CancelToken::new(), &mut |_| {}).expect("runs") {
                    JobOutput::Simulation(r) => r,
                    _ => unreachable!("a simulation job answers with a simulation report"),
                },
            )
        })
    });
    group.finish();
}

criterion_group!(simulation, benches);
criterion_main!(simulation);
