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

/// The integer whose order is `f64::total_cmp`'s (the transformation that method applies):
/// selection on these is a plain integer selection, about twice as fast as one that
/// compares floats through `total_cmp` at every step.
fn total_order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    bits ^ (((bits >> 63) as u64 >> 1) as i64)
}

/// The f64 of a [`total_order_key`] (the transformation is its own inverse: it keeps the
/// sign bit, which decides it).
fn from_total_order_key(key: i64) -> f64 {
    f64::from_bits((key ^ (((key >> 63) as u64 >> 1) as i64)) as u64)
}

/// The type-7 quantiles at `qs` (ascending) of the values whose [`total_order_key`]s are
/// `keys`, by selection instead of sorting: O(n) each, and the same numbers as [`quantile`]
/// of the sorted data, bit for bit (the order statistics of a total order are unique, and
/// the keys map back to the very values). Reorders `keys`.
///
/// Each quantile needs two neighbouring order statistics, lo and hi = lo + 1: one is selected
/// and the other is the least key right of it or the greatest left of it, whichever scan is
/// shorter (at 5 % of 2000 paths the greatest of the 100 keys left of hi, where the least
/// right of lo scanned 1900). (Floyd and Rivest's SELECT, about n comparisons against two
/// to three n, ran these quantiles 2.5× slower than `select_nth_unstable`: its branches
/// mispredict on random data, where the standard library partitions without branches.)
fn quantiles_by_selection<const K: usize>(keys: &mut [i64], qs: [f64; K]) -> [f64; K] {
    let n = keys.len();
    let mut out = [f64::NAN; K];
    if n == 0 {
        return out;
    }
    // Every key left of `start` is ≤ every key from `start` on, and the previous quantile's
    // lo and hi (the last two left of `start`) are in place.
    let mut start = 0;
    for (o, q) in out.iter_mut().zip(qs) {
        let pos = q * (n - 1) as f64;
        let lo = pos.floor() as usize;
        let hi = (lo + 1).min(n - 1);
        if hi >= start {
            if lo < start {
                // lo is the previous quantile's hi: hi is the least key from `start` on.
                bring_least_to(keys, start);
            } else if hi == lo {
                select(keys, start, lo);
            } else if n - 1 - lo <= hi - start {
                select(keys, start, lo);
                bring_least_to(keys, lo + 1);
            } else {
                select(keys, start, hi);
                bring_greatest_to(keys, start, lo);
            }
            start = hi + 1;
        }
        let (at_lo, at_hi) = (
            from_total_order_key(keys[lo]),
            from_total_order_key(keys[hi]),
        );
        *o = at_lo + (pos - lo as f64) * (at_hi - at_lo);
    }
    out
}

/// Swaps the least of `keys[at..]` to `at`.
fn bring_least_to(keys: &mut [i64], at: usize) {
    if let Some((k, _)) = keys[at..].iter().enumerate().min_by_key(|&(_, x)| *x) {
        keys.swap(at, at + k);
    }
}

/// Swaps the greatest of `keys[from..=at]` to `at`.
fn bring_greatest_to(keys: &mut [i64], from: usize, at: usize) {
    if let Some((k, _)) = keys[from..=at].iter().enumerate().max_by_key(|&(_, x)| *x) {
        keys.swap(at, from + k);
    }
}

/// Puts the k-th least key of `keys[from..]` at k, those ≤ it left and those ≥ it right.
fn select(keys: &mut [i64], from: usize, k: usize) {
    keys[from..].select_nth_unstable(k - from);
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

/// Grid times whose statistics are computed together (see [`statistics`]).
pub(crate) const TIME_BLOCK: usize = 32;

/// Per-time statistics of e_p over the paths.
///
/// Every sum runs over the paths in path order, from −0.0 like `Iterator::sum`, so the
/// numbers are those of a plain loop over the times, bit for bit. They are computed for
/// [`TIME_BLOCK`] grid times at once, from a tile of e_p laid out [path][time]: a sum over
/// the paths for one time is a chain of dependent additions (bound by the adder's
/// latency), and [`TIME_BLOCK`] independent chains side by side run at the adder's
/// throughput instead (vector lanes over the times). That made the statistics about twice
/// as fast; the quantiles' selections are what remains.
pub fn statistics(e_p: &EpSamples) -> PathStatistics {
    let mut builder = StatisticsBuilder::new(e_p.paths, e_p.steps, e_p.p);
    builder.add(e_p, 0);
    builder.finish()
}

/// [`statistics`] a stretch of grid times at a time, in order (the engine's chunks of
/// [`super::run_engine_streaming`]): the same numbers, without holding every path's e_p.
pub(crate) struct StatisticsBuilder {
    paths: usize,
    steps: usize,
    p: usize,
    mean: Vec<Vec<f64>>,
    stderr: Vec<Vec<f64>>,
    q05: Vec<Vec<f64>>,
    q50: Vec<Vec<f64>>,
    q95: Vec<Vec<f64>>,
    keys: Vec<i64>,
    late_sum: f64,
    late_count: usize,
    ms: Vec<f64>,
    ms_se: Vec<f64>,
    /// [path][time in the block], the block's e_p of one component and Σ_r e_p,r².
    tile: Vec<f64>,
    squares: Vec<f64>,
    /// Per component: Σ_paths e_p,r² at each time of the block (for the late RMS).
    late_parts: Vec<[f64; TIME_BLOCK]>,
}

impl StatisticsBuilder {
    /// For a run of `paths` paths over grid times 0..=`steps` with `p` components.
    pub(crate) fn new(paths: usize, steps: usize, p: usize) -> Self {
        let times = steps + 1;
        Self {
            paths,
            steps,
            p,
            mean: Vec::with_capacity(times),
            stderr: Vec::with_capacity(times),
            q05: Vec::with_capacity(times),
            q50: Vec::with_capacity(times),
            q95: Vec::with_capacity(times),
            keys: Vec::with_capacity(paths),
            late_sum: 0.0,
            late_count: 0,
            ms: Vec::with_capacity(times),
            ms_se: Vec::with_capacity(times),
            tile: vec![0.0; paths * TIME_BLOCK],
            squares: vec![0.0; paths * TIME_BLOCK],
            late_parts: vec![[0.0; TIME_BLOCK]; p],
        }
    }

    /// Adds the grid times of `e_p` (all the run's paths), which are the run's times
    /// `first_time..=first_time + e_p.steps`: the next ones after those added so far.
    pub(crate) fn add(&mut self, e_p: &EpSamples, first_time: usize) {
        debug_assert_eq!(first_time, self.ms.len(), "times are added in order");
        let (paths, steps) = (self.paths, self.steps);
        let n = paths as f64;
        let times = e_p.steps + 1;
        let Self {
            tile,
            squares,
            late_parts,
            keys,
            ..
        } = self;
        for t0 in (0..times).step_by(TIME_BLOCK) {
            let block = TIME_BLOCK.min(times - t0);
            squares.fill(0.0);
            let mut rows: Vec<[Vec<f64>; 5]> = (0..block).map(|_| Default::default()).collect();
            for (r, late_part) in late_parts.iter_mut().enumerate() {
                e_p.tile(t0, block, r, tile);
                for (s, v) in squares.iter_mut().zip(tile.iter()) {
                    *s += v * v;
                }
                let sums = column_sums(tile, paths, |v, _| v);
                let m: [f64; TIME_BLOCK] = std::array::from_fn(|k| sums[k] / n);
                let deviations = column_sums(tile, paths, |v, k| (v - m[k]) * (v - m[k]));
                *late_part = column_sums(tile, paths, |v, _| v * v);
                for (k, row) in rows.iter_mut().enumerate() {
                    let var = if paths > 1 {
                        deviations[k] / (n - 1.0)
                    } else {
                        0.0
                    };
                    keys.clear();
                    keys.extend(
                        tile[k..]
                            .iter()
                            .step_by(TIME_BLOCK)
                            .map(|&v| total_order_key(v)),
                    );
                    let [a, b, c] = quantiles_by_selection(keys, [0.05, 0.50, 0.95]);
                    for (column, value) in row.iter_mut().zip([m[k], (var / n).sqrt(), a, b, c]) {
                        column.push(value);
                    }
                }
            }
            let square_sums = column_sums(squares, paths, |s, _| s);
            let m2: [f64; TIME_BLOCK] = std::array::from_fn(|k| square_sums[k] / n);
            let square_deviations = column_sums(squares, paths, |s, k| (s - m2[k]) * (s - m2[k]));
            for (k, [m_row, s_row, a, b, c]) in rows.into_iter().enumerate() {
                if 2 * (first_time + t0 + k) >= steps {
                    for part in late_parts.iter() {
                        self.late_sum += part[k];
                        self.late_count += paths;
                    }
                }
                let var2 = if paths > 1 {
                    square_deviations[k] / (n - 1.0)
                } else {
                    0.0
                };
                self.ms.push(m2[k]);
                self.ms_se.push((var2 / n).sqrt());
                self.mean.push(m_row);
                self.stderr.push(s_row);
                self.q05.push(a);
                self.q50.push(b);
                self.q95.push(c);
            }
        }
    }

    /// The statistics of every time added.
    pub(crate) fn finish(self) -> PathStatistics {
        let (paths, p) = (self.paths, self.p);
        PathStatistics {
            mean_e_p: self.mean,
            stderr_e_p: (paths > 1).then_some(self.stderr),
            quantiles: Quantiles {
                p05: self.q05,
                p50: self.q50,
                p95: self.q95,
            },
            // late_sum adds ‖e_p‖² over (path, time) pairs; there are late_count / p of them.
            late_rms_e_p: {
                let pairs = self.late_count / p.max(1);
                let rms = (self.late_sum / pairs.max(1) as f64).sqrt();
                (pairs > 0 && rms.is_finite()).then_some(rms)
            },
            ms_e_p: self.ms,
            ms_e_p_stderr: (paths > 1).then_some(self.ms_se),
        }
    }
}

/// Σ over the paths, in path order from −0.0 (as `Iterator::sum`), of `f(value, k)` for each
/// time k of a [path][time] tile: [`TIME_BLOCK`] independent sums side by side.
#[inline(always)]
fn column_sums(tile: &[f64], paths: usize, f: impl Fn(f64, usize) -> f64) -> [f64; TIME_BLOCK] {
    let mut acc = [-0.0; TIME_BLOCK];
    for row in tile.chunks_exact(TIME_BLOCK).take(paths) {
        for (k, (a, &v)) in acc.iter_mut().zip(row).enumerate() {
            *a += f(v, k);
        }
    }
    acc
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
    use super::super::LANES;
    use super::*;

    /// The statistics as a plain loop over the times (what [`statistics`] computes by
    /// blocks), for the bit-for-bit comparison.
    fn statistics_reference(e_p: &EpSamples) -> PathStatistics {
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
            let (mut m_row, mut s_row, mut a, mut b, mut c) =
                (vec![], vec![], vec![], vec![], vec![]);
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
                let mut sorted = values.clone();
                sorted.sort_by(f64::total_cmp);
                let [q05, q50, q95] = [0.05, 0.50, 0.95].map(|q| quantile(&sorted, q));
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

    /// The keys order like `f64::total_cmp` and map back to the same bits (±0, ±∞, NaNs of
    /// either sign, subnormals).
    /// The statistics by blocks of times equal the plain loop's, bit for bit: several
    /// components, a last batch and a last time block that are not full, one path (no
    /// standard errors), and values with ties, ±0 (all −0.0 at one time), ±∞ and NaN.
    #[test]
    fn statistics_by_time_blocks_equal_the_plain_loop_bit_for_bit() {
        let shapes: [(usize, usize, usize); 5] = [
            (70, 40, 2),
            (1, 33, 1),
            (32, 31, 1),
            (65, 100, 3),
            (5, 0, 1),
        ];
        for (paths, steps, p) in shapes {
            let batches = (0..paths.div_ceil(LANES))
                .map(|b| {
                    let count = LANES.min(paths - b * LANES);
                    // Mostly finite values, a special (±∞, NaN) in about one in 200.
                    let mut v: Vec<f64> =
                        data(b as u64 + 11 * paths as u64, (steps + 1) * count * p)
                            .into_iter()
                            .enumerate()
                            .map(|(i, x)| {
                                if x.is_finite() || (b + i) % 13 == 0 {
                                    x
                                } else {
                                    (i % 7) as f64 * 0.1 - 0.3
                                }
                            })
                            .collect();
                    // One grid time where every value is −0.0.
                    if steps > 3 {
                        v[3 * count * p..4 * count * p].fill(-0.0);
                    }
                    v
                })
                .collect();
            let e_p = EpSamples {
                batches,
                paths,
                steps,
                p,
            };
            let (got, want) = (
                bit_patterns(&statistics(&e_p)),
                bit_patterns(&statistics_reference(&e_p)),
            );
            assert_eq!(got.len(), want.len(), "paths {paths}, steps {steps}, p {p}");
            if let Some(i) = (0..got.len()).find(|&i| got[i] != want[i]) {
                panic!(
                    "paths {paths}, steps {steps}, p {p}: number {i} differs: {:?} vs {:?}",
                    got[i], want[i]
                );
            }
        }
    }

    /// Every number of the statistics as its bits, every NaN as one pattern (−0 differs from
    /// 0; a NaN's sign and payload are not specified through arithmetic, and JSON has none).
    fn bit_patterns(s: &PathStatistics) -> Vec<u64> {
        let bits = |v: &f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
        let rows = |m: &Vec<Vec<f64>>| m.iter().flatten().map(bits).collect::<Vec<_>>();
        let mut out = rows(&s.mean_e_p);
        out.extend(s.stderr_e_p.as_ref().map(rows).unwrap_or_default());
        out.extend(rows(&s.quantiles.p05));
        out.extend(rows(&s.quantiles.p50));
        out.extend(rows(&s.quantiles.p95));
        out.extend(s.ms_e_p.iter().map(bits));
        out.extend(s.ms_e_p_stderr.iter().flatten().map(bits));
        out.push(s.late_rms_e_p.as_ref().map_or(1, bits));
        out.push(s.mean_e_p.len() as u64);
        out
    }

    #[test]
    fn total_order_keys_order_like_total_cmp_and_map_back_bit_for_bit() {
        let mut values = data(7, 500);
        values.extend([
            -f64::NAN,
            f64::MIN_POSITIVE / 4.0,
            -f64::MIN_POSITIVE / 4.0,
            f64::MAX,
            f64::MIN,
        ]);
        for a in &values {
            assert_eq!(
                from_total_order_key(total_order_key(*a)).to_bits(),
                a.to_bits()
            );
            for b in values.iter().step_by(7) {
                assert_eq!(
                    total_order_key(*a).cmp(&total_order_key(*b)),
                    a.total_cmp(b)
                );
            }
        }
    }

    #[test]
    fn quantiles_by_selection_equal_those_of_the_sorted_data_bit_for_bit() {
        let qs = [0.0, 0.05, 0.05, 0.5, 0.95, 1.0];
        for seed in 0..300 {
            for n in [1, 2, 3, 7, 20, 21, 64, 199, 602, 2000, 2001] {
                let mut sorted = data(seed, n);
                // Also already sorted, reversed and constant data (a pivot's worst cases).
                match seed {
                    0 => sorted.sort_by(f64::total_cmp),
                    1 => sorted.sort_by(|a, b| b.total_cmp(a)),
                    2 => sorted.fill(0.25),
                    _ => {}
                }
                let shuffled = sorted.clone();
                sorted.sort_by(f64::total_cmp);
                let mut keys: Vec<i64> = shuffled.iter().map(|&v| total_order_key(v)).collect();
                let got = quantiles_by_selection(&mut keys, qs);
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
