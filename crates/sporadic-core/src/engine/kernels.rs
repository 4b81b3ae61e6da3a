//! The lane kernels of the engine: sparse-row × batch products over [`LANES`] contiguous
//! lanes, compiled with fused multiply-adds (AVX2, AVX-512) when the CPU has them, plain
//! multiply-add otherwise (SSE2 on x86-64, SIMD128 on wasm32 as LLVM vectorizes it), and in
//! wasm32 release builds written in f64x2 operations (module `simd128`: the web build's LTO
//! does not vectorize). `SPORADIC_SIMD` caps the level.

use super::LANES;
use super::propagator::SparseRows;

/// The batch step out = Φ s over [`LANES`] lanes (`FMA`: fused multiply-adds).
#[inline(always)]
pub(crate) fn step_batch<const FMA: bool>(phi: &SparseRows, s: &[f64], out: &mut [f64]) {
    for (i, row) in phi.0.iter().enumerate() {
        let o: &mut [f64; LANES] = (&mut out[i * LANES..(i + 1) * LANES])
            .try_into()
            .expect("lane block");
        sparse_row_times::<FMA>(row, s, o);
    }
}

#[inline(always)]
pub(crate) fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// acc[l] = Σ_rows (row · s_l)² over the lanes (a squared norm of a linear read-out).
#[inline(always)]
pub(crate) fn squared_norm_batch<const FMA: bool>(
    rows: &SparseRows,
    s: &[f64],
    acc: &mut [f64; LANES],
) {
    #[cfg(all(
        target_arch = "wasm32",
        target_feature = "simd128",
        not(debug_assertions)
    ))]
    if !FMA {
        return simd128::squared_norm_batch(rows, s, acc);
    }
    lanes_squared_norm::<FMA>(rows, s, acc)
}

/// [`squared_norm_batch`] lane by lane.
#[inline(always)]
fn lanes_squared_norm<const FMA: bool>(rows: &SparseRows, s: &[f64], acc: &mut [f64; LANES]) {
    *acc = [0.0; LANES];
    let mut y = [0.0; LANES];
    for row in &rows.0 {
        lanes_row_times::<FMA>(row, s, &mut y);
        for l in 0..LANES {
            acc[l] = madd::<FMA>(y[l], y[l], acc[l]);
        }
    }
}

/// y[l] = row · s_l over the lanes. The sum runs in a local accumulator (registers), not in
/// `y`, which may be the batch's state in memory.
#[inline(always)]
pub(crate) fn sparse_row_times<const FMA: bool>(
    row: &[(usize, f64)],
    s: &[f64],
    y: &mut [f64; LANES],
) {
    #[cfg(all(
        target_arch = "wasm32",
        target_feature = "simd128",
        not(debug_assertions)
    ))]
    if !FMA {
        return simd128::sparse_row_times(row, s, y);
    }
    lanes_row_times::<FMA>(row, s, y)
}

/// [`sparse_row_times`] lane by lane (what LLVM vectorizes natively).
#[inline(always)]
fn lanes_row_times<const FMA: bool>(row: &[(usize, f64)], s: &[f64], y: &mut [f64; LANES]) {
    let mut acc = [0.0; LANES];
    for &(j, v) in row {
        let x: &[f64; LANES] = (&s[j * LANES..(j + 1) * LANES])
            .try_into()
            .expect("lane block");
        for l in 0..LANES {
            acc[l] = madd::<FMA>(v, x[l], acc[l]);
        }
    }
    *y = acc;
}

/// The wasm32 kernels, written with SIMD128 (f64x2) operations rather than left to LLVM's
/// auto-vectorizer: the web build links the worker with fat LTO at opt-level "s" (its
/// download size), whose post-link pipeline does not vectorize, and the worker's engine ran
/// scalar there (no `f64x2.mul` in its wasm; 2000 paths × 2000 steps of Example 1 took
/// 0.58 s in the browser's worker against 0.26 s of the same code under node's opt-level 3).
/// Each lane computes v·x + acc, a product then a sum, as the generic kernel does, so the
/// numbers are the generic kernel's, bit for bit. Used by release builds only: where LLVM's
/// vectorizer runs (opt-level 2 without LTO: the tests and CI's smoke build, with debug
/// assertions), the lane-by-lane kernel is faster (node, Example 1: 9.2e6 path-steps/s
/// against 2.8e6 for these, whose sixteen accumulators stay in memory at opt-level 2).
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[cfg_attr(debug_assertions, allow(dead_code))]
mod simd128 {
    use core::arch::wasm32::{f64x2, f64x2_add, f64x2_extract_lane, f64x2_mul, f64x2_splat, v128};

    use super::super::propagator::SparseRows;
    use super::LANES;

    /// f64x2 vectors of a lane block.
    const VECTORS: usize = LANES / 2;

    #[inline(always)]
    fn load(x: &[f64; LANES]) -> [v128; VECTORS] {
        std::array::from_fn(|k| f64x2(x[2 * k], x[2 * k + 1]))
    }

    #[inline(always)]
    fn store(v: &[v128; VECTORS], y: &mut [f64; LANES]) {
        for (k, v) in v.iter().enumerate() {
            y[2 * k] = f64x2_extract_lane::<0>(*v);
            y[2 * k + 1] = f64x2_extract_lane::<1>(*v);
        }
    }

    /// [`super::sparse_row_times`] in f64x2: the sixteen accumulators of a lane block, one
    /// pass over the row. (Tried at a2741f8: four named accumulators, four passes over the
    /// row for 8 lanes each, for the opt-level-2 build; in the release worker it ran the
    /// browser's Monte-Carlo ~1.6× slower, 0.54 → 0.85 s, and debug builds no longer use
    /// these kernels.)
    #[inline(always)]
    pub(super) fn sparse_row_times(row: &[(usize, f64)], s: &[f64], y: &mut [f64; LANES]) {
        let mut acc = [f64x2_splat(0.0); VECTORS];
        for &(j, v) in row {
            let x: &[f64; LANES] = (&s[j * LANES..(j + 1) * LANES])
                .try_into()
                .expect("lane block");
            let (v, x) = (f64x2_splat(v), load(x));
            for (a, x) in acc.iter_mut().zip(x) {
                *a = f64x2_add(f64x2_mul(v, x), *a);
            }
        }
        store(&acc, y);
    }

    /// [`super::squared_norm_batch`] in f64x2.
    #[inline(always)]
    pub(super) fn squared_norm_batch(rows: &SparseRows, s: &[f64], acc: &mut [f64; LANES]) {
        let mut sum = [f64x2_splat(0.0); VECTORS];
        let mut y = [0.0; LANES];
        for row in &rows.0 {
            sparse_row_times(row, s, &mut y);
            for (a, y) in sum.iter_mut().zip(load(&y)) {
                *a = f64x2_add(f64x2_mul(y, y), *a);
            }
        }
        store(&sum, acc);
    }
}

/// The instruction sets the batch kernels can be compiled for (x86-64; other targets use the
/// generic kernel only).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// Plain multiply and add (SSE2 on x86-64, SIMD128 on wasm32).
    Generic,
    /// AVX2 with fused multiply-adds.
    Avx2,
    /// AVX-512 with fused multiply-adds.
    Avx512,
}

/// The best level the CPU supports, capped by the environment variable `SPORADIC_SIMD`
/// (`generic`, `avx2`, `avx512`): for benchmarks, and for results free of fused
/// multiply-adds (`generic`), which then agree with other machines to the last bit.
#[cfg(target_arch = "x86_64")]
pub fn simd_level() -> SimdLevel {
    {
        use std::sync::OnceLock;
        static LEVEL: OnceLock<SimdLevel> = OnceLock::new();
        *LEVEL.get_or_init(|| {
            let fma = std::arch::is_x86_feature_detected!("fma");
            let best = if fma && std::arch::is_x86_feature_detected!("avx512f") {
                SimdLevel::Avx512
            } else if fma && std::arch::is_x86_feature_detected!("avx2") {
                SimdLevel::Avx2
            } else {
                SimdLevel::Generic
            };
            let cap = match std::env::var("SPORADIC_SIMD").as_deref() {
                Ok("generic") => SimdLevel::Generic,
                Ok("avx2") => SimdLevel::Avx2,
                _ => SimdLevel::Avx512,
            };
            best.min(cap)
        })
    }
}

#[cfg(all(test, target_arch = "wasm32", target_feature = "simd128"))]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test as test;

    /// A deterministic stream of values with ties, ±0, tiny and huge magnitudes.
    fn values(seed: u64, n: usize) -> Vec<f64> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..n)
            .map(|i| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let unit = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                match i % 11 {
                    0 => -0.0,
                    1 => unit * 1e-300,
                    2 => unit * 1e300,
                    _ => unit,
                }
            })
            .collect()
    }

    /// The f64x2 kernels give the lane-by-lane kernels' numbers, bit for bit.
    #[test]
    fn simd128_kernels_equal_the_lane_by_lane_kernels_bit_for_bit() {
        let d = 7;
        for seed in 0..40u64 {
            let s = values(seed, d * LANES);
            let coefficients = values(seed + 1000, 2 * d);
            let rows = SparseRows(
                (0..3)
                    .map(|r| {
                        (0..d)
                            .filter(|j| !(j + r + seed as usize).is_multiple_of(3))
                            .map(|j| (j, coefficients[r * 2 + j % 2]))
                            .collect()
                    })
                    .collect(),
            );
            for row in &rows.0 {
                let (mut a, mut b) = ([0.0; LANES], [0.0; LANES]);
                simd128::sparse_row_times(row, &s, &mut a);
                lanes_row_times::<false>(row, &s, &mut b);
                assert!(
                    a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                    "seed {seed}"
                );
            }
            let (mut a, mut b) = ([0.0; LANES], [0.0; LANES]);
            simd128::squared_norm_batch(&rows, &s, &mut a);
            lanes_squared_norm::<false>(&rows, &s, &mut b);
            assert!(
                a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                "seed {seed}"
            );
        }
    }
}
