//! The event sequences of the sampling processes ([`SamplingProcess`], validated with the
//! scenario): every process is a renewal process started at t = 0 (t = 0 is not a sample)
//! with mean interval 1/λ; only Poisson is the theory's.
//!
//! Reproducibility: each path has its own ChaCha8 stream, derived from (seed, path index), so
//! a path's samples do not depend on how paths are split over threads; the transcendental
//! functions come from the `libm` crate, so native and wasm32 draw identical sample times.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

pub use crate::scenario::SamplingProcess;

/// The random stream of one path: ChaCha8 seeded by the run's seed, on the path's own stream.
pub struct PathRng(ChaCha8Rng);

impl PathRng {
    pub fn new(seed: u64, path: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(path);
        Self(rng)
    }

    /// Uniform on [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard exponential, −ln(1 − U).
    pub fn exponential(&mut self) -> f64 {
        -libm::log1p(-self.uniform())
    }

    /// Standard normal by Box–Muller (one draw per pair of uniforms).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * std::f64::consts::PI * u2)
    }
}

/// The sample instants of one path and the noise on each sampled y_p.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathEvents {
    /// Sample instants in (0, horizon], nondecreasing.
    pub times: Vec<f64>,
    /// p noise values per sample, in sample order; empty when the run has no noise.
    pub noise: Vec<f64>,
}

impl PathEvents {
    /// Samples without noise at the given instants.
    pub fn at_times(times: Vec<f64>) -> Self {
        Self {
            times,
            noise: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The noise added to sample k's p outputs (zeros when the run has none).
    pub fn noise_of(&self, k: usize, p: usize, out: &mut [f64]) {
        if self.noise.is_empty() {
            out[..p].fill(0.0);
        } else {
            out[..p].copy_from_slice(&self.noise[k * p..(k + 1) * p]);
        }
    }
}

/// Bounds on the sample instants drawn, counted while drawing: the count is a random variable
/// (a Pareto shape near 1 gives orders of magnitude more samples than λ × horizon).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventLimits {
    /// Most samples over all paths.
    pub total: usize,
    /// Most samples of one path within one grid step of length `step`.
    pub per_step: usize,
    pub step: f64,
}

/// A bound of [`EventLimits`] reached while drawing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventCap {
    /// More than `total` samples over all paths (reached on `path` at time `time`).
    Total { path: usize, time: f64 },
    /// More than `per_step` samples of `path` in the grid step ending at `time`.
    PerStep { path: usize, time: f64 },
}

/// The sample instants of one path on (0, horizon], with measurement noise of standard
/// deviation `noise` on each of the p outputs. Draw order per sample: the interval, then the
/// p noise values. `drawn` counts the samples of all paths so far, against `limits`.
#[allow(clippy::too_many_arguments)]
pub fn path_events(
    process: &SamplingProcess,
    horizon: f64,
    noise: f64,
    p: usize,
    rng: &mut PathRng,
    path: usize,
    limits: &EventLimits,
    drawn: &mut usize,
) -> Result<PathEvents, EventCap> {
    let mut out = PathEvents::default();
    let mut t = 0.0;
    let mut k: u64 = 0;
    // Samples in the current grid step (index ⌈t/h⌉ − 1, as the engine assigns them).
    let (mut step_index, mut in_step) = (usize::MAX, 0usize);
    loop {
        k += 1;
        let interval = match *process {
            SamplingProcess::Poisson { rate } => rng.exponential() / rate,
            SamplingProcess::Periodic { rate } => {
                // k / λ directly, so the instants do not drift by accumulated rounding.
                let next = k as f64 / rate;
                next - t
            }
            SamplingProcess::Uniform { rate } => rng.uniform() * 2.0 / rate,
            SamplingProcess::Erlang { rate, shape } => {
                let lam = rate * shape as f64;
                (0..shape).map(|_| rng.exponential()).sum::<f64>() / lam
            }
            SamplingProcess::Pareto { rate, shape } => {
                let scale = (shape - 1.0) / (shape * rate);
                scale * libm::pow(1.0 - rng.uniform(), -1.0 / shape)
            }
        };
        t = match *process {
            SamplingProcess::Periodic { rate } => k as f64 / rate,
            _ => t + interval,
        };
        if t > horizon {
            break;
        }
        *drawn += 1;
        if *drawn > limits.total {
            return Err(EventCap::Total { path, time: t });
        }
        let index = ((t / limits.step).ceil() as usize).saturating_sub(1);
        if index == step_index {
            in_step += 1;
            if in_step > limits.per_step {
                return Err(EventCap::PerStep { path, time: t });
            }
        } else {
            (step_index, in_step) = (index, 1);
        }
        out.times.push(t);
        if noise > 0.0 {
            for _ in 0..p {
                out.noise.push(noise * rng.normal());
            }
        }
    }
    Ok(out)
}

/// Draws the events of every path (each from its own stream), in path order.
#[allow(clippy::too_many_arguments)]
pub fn draw_events(
    process: &SamplingProcess,
    horizon: f64,
    noise: f64,
    p: usize,
    paths: usize,
    seed: u64,
    limits: &EventLimits,
) -> Result<Vec<PathEvents>, EventCap> {
    let mut drawn = 0;
    (0..paths)
        .map(|k| {
            path_events(
                process,
                horizon,
                noise,
                p,
                &mut PathRng::new(seed, k as u64),
                k,
                limits,
                &mut drawn,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNBOUNDED: EventLimits = EventLimits {
        total: usize::MAX,
        per_step: usize::MAX,
        step: 1.0,
    };

    fn events(
        process: &SamplingProcess,
        horizon: f64,
        noise: f64,
        seed: u64,
        path: u64,
    ) -> PathEvents {
        let mut drawn = 0;
        let mut rng = PathRng::new(seed, path);
        path_events(
            process, horizon, noise, 1, &mut rng, 0, &UNBOUNDED, &mut drawn,
        )
        .expect("unbounded")
    }

    fn mean_interval(process: SamplingProcess) -> f64 {
        let mut total = 0.0;
        let mut count = 0usize;
        for path in 0..200 {
            let ev = events(&process, 200.0, 0.0, 7, path);
            total += ev.times.last().copied().unwrap_or(0.0);
            count += ev.len();
        }
        total / count as f64
    }

    #[test]
    fn every_process_has_mean_interval_one_over_lambda() {
        let rate = 2.0;
        for process in [
            SamplingProcess::Poisson { rate },
            SamplingProcess::Periodic { rate },
            SamplingProcess::Uniform { rate },
            SamplingProcess::Erlang { rate, shape: 3 },
            SamplingProcess::Pareto { rate, shape: 3.0 },
        ] {
            let m = mean_interval(process);
            assert!(
                (m - 0.5).abs() < 0.01,
                "{}: mean interval {m}",
                process.name()
            );
        }
    }

    #[test]
    fn streams_depend_only_on_seed_and_path() {
        let p = SamplingProcess::Poisson { rate: 2.0 };
        let a = events(&p, 10.0, 0.1, 1, 5);
        let b = events(&p, 10.0, 0.1, 1, 5);
        let c = events(&p, 10.0, 0.1, 1, 6);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(
            a.noise.len(),
            a.len(),
            "one noise value per sample and output"
        );
    }

    #[test]
    fn drawing_stops_at_the_counted_caps() {
        // A Pareto shape just above 1 draws bursts of tiny intervals: the counts, not the
        // expectation λ × horizon, decide.
        let heavy = SamplingProcess::Pareto {
            rate: 2.0,
            shape: 1.000001,
        };
        let limits = EventLimits {
            total: 10_000,
            per_step: 64,
            step: 0.01,
        };
        let e = draw_events(&heavy, 20.0, 0.0, 1, 4, 1, &limits).expect_err("capped");
        assert!(matches!(e, EventCap::PerStep { path: 0, .. }), "{e:?}");
        let fast = SamplingProcess::Periodic { rate: 1000.0 };
        let loose = EventLimits {
            per_step: 1000,
            ..limits
        };
        let e = draw_events(&fast, 20.0, 0.0, 1, 4, 1, &loose).expect_err("capped");
        assert_eq!(
            e,
            EventCap::Total {
                path: 0,
                time: 10.001
            }
        );
        assert!(draw_events(&fast, 1.0, 0.0, 1, 4, 1, &loose).is_ok());
    }
}
