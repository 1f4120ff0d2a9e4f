//! `dgn bench peak`: the machine's FP32 peak, the yardstick of the learner's GEMM efficiency.
//!
//! The peak is measured, not taken from a datasheet: a loop of independent fused multiply-adds
//! in registers (12 accumulators, enough to cover the FMA latency on current cores), at the widest
//! vector width the CPU has (AVX-512, else AVX2), on one thread and on every thread at once.
//! A square 1024³ `gemm` (the crate the fused critic uses) gives what a real GEMM reaches.

use std::time::Instant;

use rayon::prelude::*;

#[derive(Debug, Clone, serde::Serialize)]
pub struct PeakBench {
    /// `avx512f` or `avx2+fma` (or `none`: no FMA loop on this CPU).
    pub isa: String,
    /// FMA-loop GFLOP/s on one thread.
    pub fma_gflop_per_s_1: f64,
    /// FMA-loop GFLOP/s on `threads` threads together.
    pub fma_gflop_per_s_all: f64,
    pub threads: usize,
    /// 1024³ single-threaded `gemm` GFLOP/s.
    pub gemm_1024_gflop_per_s_1: f64,
}

const ACC: usize = 12;

/// Flops of `iters` rounds of the FMA loop at `lanes` lanes.
fn fma_flops(iters: u64, lanes: usize) -> f64 {
    (iters as usize * ACC * lanes * 2) as f64
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn fma_loop_avx512(iters: u64) -> f32 {
    use std::arch::x86_64::*;
    let mut acc = [_mm512_set1_ps(0.0); ACC];
    let (a, b) = (_mm512_set1_ps(0.999_99), _mm512_set1_ps(1e-6));
    for _ in 0..iters {
        for v in acc.iter_mut() {
            *v = _mm512_fmadd_ps(*v, a, b);
        }
    }
    acc.iter().map(|v| _mm512_reduce_add_ps(*v)).sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fma_loop_avx2(iters: u64) -> f32 {
    use std::arch::x86_64::*;
    let mut acc = [_mm256_set1_ps(0.0); ACC];
    let (a, b) = (_mm256_set1_ps(0.999_99), _mm256_set1_ps(1e-6));
    for _ in 0..iters {
        for v in acc.iter_mut() {
            *v = _mm256_fmadd_ps(*v, a, b);
        }
    }
    let mut out = [0f32; 8];
    let mut s = 0.0;
    for v in acc {
        _mm256_storeu_ps(out.as_mut_ptr(), v);
        s += out.iter().sum::<f32>();
    }
    s
}

/// The widest FMA loop this CPU runs, as `(name, lanes, loop)`.
#[allow(clippy::type_complexity)]
fn fma_kernel() -> Option<(&'static str, usize, fn(u64) -> f32)> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F.
            return Some(("avx512f", 16, |n| unsafe { fma_loop_avx512(n) }));
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has AVX2 and FMA.
            return Some(("avx2+fma", 8, |n| unsafe { fma_loop_avx2(n) }));
        }
    }
    None
}

/// Best of `reps` timings of `f`, in seconds.
fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

pub fn bench_peak(threads: usize) -> PeakBench {
    let iters = 20_000_000u64;
    let (isa, one, all) = match fma_kernel() {
        Some((name, lanes, kernel)) => {
            let one = best_of(3, || {
                std::hint::black_box(kernel(std::hint::black_box(iters)));
            });
            let all = best_of(3, || {
                (0..threads).into_par_iter().for_each(|_| {
                    std::hint::black_box(kernel(std::hint::black_box(iters)));
                })
            });
            let flops = fma_flops(iters, lanes);
            (name, 1e-9 * flops / one, 1e-9 * flops * threads as f64 / all)
        }
        None => ("none", f64::NAN, f64::NAN),
    };
    let n = 1024;
    let a: Vec<f32> = (0..n * n).map(|i| (i % 7) as f32 * 0.1).collect();
    let b: Vec<f32> = (0..n * n).map(|i| (i % 5) as f32 * 0.1).collect();
    let mut c = vec![0f32; n * n];
    let gemm_s = best_of(3, || {
        // SAFETY: three n×n row-major buffers.
        unsafe {
            dgn_core::advanced::fused::kernels::matmul(
                n,
                n,
                n,
                c.as_mut_ptr(),
                n,
                false,
                a.as_ptr(),
                n,
                1,
                b.as_ptr(),
                n,
                1,
            )
        }
    });
    std::hint::black_box(&c);
    PeakBench {
        isa: isa.into(),
        fma_gflop_per_s_1: one,
        fma_gflop_per_s_all: all,
        threads,
        gemm_1024_gflop_per_s_1: 2e-9 * (n * n * n) as f64 / gemm_s,
    }
}
