//! Statistics of the engine's paths: per-time mean, standard error and quantiles of e_p, and
//! the histogram of the inter-sample gaps.

use serde::{Deserialize, Serialize};

use super::EpSamples;
use crate::sampling::PathEvents;

/// Per-time statistics of e_p over the paths.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PathStatistics {
    /// [time][component]
    pub mean_e_p: Vec<Vec<f64>>,
    /// Standard error of the mean, [time][component]; absent for a single path (undefined).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stderr_e_p: Option<Vec<Vec<f64>>>,
    pub quantiles: Quantiles,
    /// √(mean of ‖e_p‖² over the paths and the grid times of the second half of the horizon):
    /// one number for how well this front end regulates once transients have faded. Absent
    /// when a value there is not finite (a diverging loop).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub late_rms_e_p: Option<f64>,
    /// Monte-Carlo E‖e_p(t)‖² per time, and its standard error (absent for one path).
    pub ms_e_p: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ms_e_p_stderr: Option<Vec<f64>>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Quantiles {
    pub p05: Vec<Vec<f64>>,
    pub p50: Vec<Vec<f64>>,
    pub p95: Vec<Vec<f64>>,
}

/// Quantile of sorted data by linear interpolation (Hyndman–Fan type 7).
#[cfg(test)]
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The type-7 quantiles at `qs` (ascending) by selection instead of sorting: O(n) each,
/// and the same numbers as [`quantile`] of the sorted data, bit for bit (the order
/// statistics of a total order are unique). Reorders `values`.
fn quantiles_by_selection<const K: usize>(values: &mut [f64], qs: [f64; K]) -> [f64; K] {
    let n = values.len();
    let mut out = [f64::NAN; K];
    if n == 0 {
        return out;
    }
    // Everything left of `start` is ≤ everything from `start` on (selection keeps that).
    let mut start = 0;
    for (o, q) in out.iter_mut().zip(qs) {
        let pos = q * (n - 1) as f64;
        let lo = pos.floor() as usize;
        let hi = (lo + 1).min(n - 1);
        let at_lo = if lo >= start {
            let (_, x, _) = values[start..].select_nth_unstable_by(lo - start, f64::total_cmp);
            *x
        } else {
            values[lo]
        };
        start = start.max(lo);
        // The next order statistic is the least of what lies right of lo.
        let at_hi = if hi == lo {
            at_lo
        } else {
            let (k, x) = values[lo + 1..]
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .map(|(k, x)| (k, *x))
                .unwrap_or((0, at_lo));
            // Bring it to lo + 1 so the order holds for the next quantile.
            values.swap(lo + 1, lo + 1 + k);
            start = start.max(lo + 1);
            x
        };
        *o = at_lo + (pos - lo as f64) * (at_hi - at_lo);
    }
    out
}

impl PathStatistics {
    /// Keeps the first `len` grid times.
    pub(crate) fn truncate(&mut self, len: usize) {
        if len < self.mean_e_p.len() {
            self.late_rms_e_p = None;
        }
        self.mean_e_p.truncate(len);
        self.ms_e_p.truncate(len);
        if let Some(s) = self.ms_e_p_stderr.as_mut() {
            s.truncate(len);
        }
        if let Some(s) = self.stderr_e_p.as_mut() {
            s.truncate(len);
        }
        self.quantiles.p05.truncate(len);
        self.quantiles.p50.truncate(len);
        self.quantiles.p95.truncate(len);
    }

    /// The first grid index with a non-finite statistic (the length when there is none).
    pub(crate) fn first_non_finite(&self) -> usize {
        [
            first_non_finite_row(&self.mean_e_p),
            self.stderr_e_p
                .as_deref()
                .map_or(usize::MAX, first_non_finite_row),
            first_non_finite_row(&self.quantiles.p05),
            first_non_finite_row(&self.quantiles.p50),
            first_non_finite_row(&self.quantiles.p95),
            first_non_finite(&self.ms_e_p),
            self.ms_e_p_stderr
                .as_deref()
                .map_or(usize::MAX, first_non_finite),
        ]
        .into_iter()
        .min()
        .unwrap_or(0)
    }
}

/// The first index whose row has a non-finite value (the length when none has).
pub(crate) fn first_non_finite_row(rows: &[Vec<f64>]) -> usize {
    rows.iter()
        .position(|r| r.iter().any(|v| !v.is_finite()))
        .unwrap_or(rows.len())
}

/// The first index of a non-finite value (the length when there is none).
pub(crate) fn first_non_finite(values: &[f64]) -> usize {
    values
        .iter()
        .position(|v| !v.is_finite())
        .unwrap_or(values.len())
}

pub fn statistics(e_p: &EpSamples) -> PathStatistics {
    let (paths, steps, p) = (e_p.paths, e_p.steps, e_p.p);
    let n = paths as f64;
    let mut mean = Vec::with_capacity(steps + 1);
    let mut stderr = Vec::with_capacity(steps + 1);
    let (mut q05, mut q50, mut q95) = (Vec::new(), Vec::new(), Vec::new());
    let mut values = Vec::with_capacity(paths);
    let (mut late_sum, mut late_count) = (0.0, 0usize);
    let mut ms = Vec::with_capacity(steps + 1);
    let mut ms_se = Vec::with_capacity(steps + 1);
    let mut squares = vec![0.0; paths];
    for t in 0..=steps {
        squares.iter_mut().for_each(|s| *s = 0.0);
        let (mut m_row, mut s_row, mut a, mut b, mut c) = (vec![], vec![], vec![], vec![], vec![]);
        for r in 0..p {
            e_p.at(t, r, &mut values);
            for (s, v) in squares.iter_mut().zip(&values) {
                *s += v * v;
            }
            if 2 * t >= steps {
                late_sum += values.iter().map(|v| v * v).sum::<f64>();
                late_count += paths;
            }
            let m: f64 = values.iter().sum::<f64>() / n;
            let var = if paths > 1 {
                values.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0)
            } else {
                0.0
            };
            m_row.push(m);
            s_row.push((var / n).sqrt());
            let [q05, q50, q95] = quantiles_by_selection(&mut values, [0.05, 0.50, 0.95]);
            a.push(q05);
            b.push(q50);
            c.push(q95);
        }
        let m2 = squares.iter().sum::<f64>() / n;
        let var2 = if paths > 1 {
            squares.iter().map(|s| (s - m2) * (s - m2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        ms.push(m2);
        ms_se.push((var2 / n).sqrt());
        mean.push(m_row);
        stderr.push(s_row);
        q05.push(a);
        q50.push(b);
        q95.push(c);
    }
    PathStatistics {
        mean_e_p: mean,
        stderr_e_p: (paths > 1).then_some(stderr),
        quantiles: Quantiles {
            p05: q05,
            p50: q50,
            p95: q95,
        },
        // late_sum adds ‖e_p‖² over (path, time) pairs; there are late_count / p of them.
        late_rms_e_p: {
            let pairs = late_count / p.max(1);
            let rms = (late_sum / pairs.max(1) as f64).sqrt();
            (pairs > 0 && rms.is_finite()).then_some(rms)
        },
        ms_e_p: ms,
        ms_e_p_stderr: (paths > 1).then_some(ms_se),
    }
}

/// Inter-sample gaps over all paths (intervals between consecutive samples, the first from
/// t = 0; the censored stretch after the last sample is not a gap).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GapHistogram {
    pub bin_width: f64,
    pub counts: Vec<usize>,
    /// Absent when no path has a sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_gap: Option<f64>,
    pub max_gap: f64,
    pub samples: usize,
}

pub fn gap_histogram(events: &[PathEvents], bins: usize) -> GapHistogram {
    let mut gaps = Vec::new();
    for path in events {
        let mut last = 0.0;
        for &t in &path.times {
            gaps.push(t - last);
            last = t;
        }
    }
    let max_gap = gaps.iter().copied().fold(0.0, f64::max);
    let bin_width = if max_gap > 0.0 {
        max_gap / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0; bins];
    for g in &gaps {
        let k = ((g / bin_width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let mean_gap = (!gaps.is_empty()).then(|| gaps.iter().sum::<f64>() / gaps.len() as f64);
    GapHistogram {
        bin_width,
        counts,
        mean_gap,
        max_gap,
        samples: gaps.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift): values with ties, ±0, ±∞ and NaN.
    fn data(seed: u64, n: usize) -> Vec<f64> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                match x % 16 {
                    0 => f64::INFINITY,
                    1 => f64::NEG_INFINITY,
                    2 => f64::NAN,
                    3 => -0.0,
                    4 => 0.0,
                    5..=8 => (x % 5) as f64, // ties
                    _ => (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5,
                }
            })
            .collect()
    }

    #[test]
    fn quantiles_by_selection_equal_those_of_the_sorted_data_bit_for_bit() {
        let qs = [0.0, 0.05, 0.05, 0.5, 0.95, 1.0];
        for seed in 0..300 {
            for n in [1, 2, 3, 7, 20, 21, 64, 199] {
                let mut sorted = data(seed, n);
                let mut shuffled = sorted.clone();
                sorted.sort_by(f64::total_cmp);
                let got = quantiles_by_selection(&mut shuffled, qs);
                for (q, g) in qs.iter().zip(got) {
                    let want = quantile(&sorted, *q);
                    assert_eq!(
                        g.to_bits(),
                        want.to_bits(),
                        "seed {seed}, n {n}, q {q}: {g} vs {want}"
                    );
                }
            }
        }
    }
}
