//! The lane kernels of the engine: sparse-row × batch products over [`LANES`] contiguous
//! lanes, compiled with fused multiply-adds (AVX2, AVX-512) when the CPU has them, plain
//! multiply-add otherwise (SSE2 on x86-64, SIMD128 on wasm32). `SPORADIC_SIMD` caps the level.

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
    *acc = [0.0; LANES];
    let mut y = [0.0; LANES];
    for row in &rows.0 {
        sparse_row_times::<FMA>(row, s, &mut y);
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
