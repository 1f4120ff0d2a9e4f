//! The fused critic's building blocks on raw `f32` slices: a strided single-threaded GEMM (the
//! callers split the work into tasks themselves, so results do not depend on the thread count)
//! and the row kernels of `Linear → LayerNorm → ReLU`, forward and backward.
//!
//! Reductions run in 16 fixed lanes: LLVM vectorises them at any SIMD width, and the summation
//! order, hence the rounding, is the same on every x86-64 machine.

/// `dst[m×n] = lhs[m×k] · rhs[k×n]`, or `dst += …` when `accumulate`, on strided views
/// (`*_rs` row stride, `*_cs` column stride, in elements).
///
/// # Safety
/// Every view must be valid for its strides and extents, and `dst` must not overlap the inputs.
#[allow(clippy::too_many_arguments)]
pub unsafe fn matmul(
    m: usize,
    n: usize,
    k: usize,
    dst: *mut f32,
    dst_rs: usize,
    accumulate: bool,
    lhs: *const f32,
    lhs_rs: usize,
    lhs_cs: usize,
    rhs: *const f32,
    rhs_rs: usize,
    rhs_cs: usize,
) {
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            for r in 0..m {
                std::ptr::write_bytes(dst.add(r * dst_rs), 0, n);
            }
        }
        return;
    }
    // gemm computes dst = alpha·dst + beta·lhs·rhs; alpha is read only with read_dst.
    gemm::gemm(
        m,
        n,
        k,
        dst,
        1,
        dst_rs as isize,
        accumulate,
        lhs,
        lhs_cs as isize,
        lhs_rs as isize,
        rhs,
        rhs_cs as isize,
        rhs_rs as isize,
        1.0f32,
        1.0f32,
        false,
        false,
        false,
        gemm::Parallelism::None,
    );
}

/// Which build of dgn-core's own kernels (the row kernels here, Adam and Polyak) runs. They give
/// the same bits at every level (see [`simd_fn!`]); the level only widens the vectors. The CPU's
/// best is the default; `DGN_SIMD=avx2` or `DGN_SIMD=baseline` forces a narrower one (an AVX2-only
/// machine's path, measured on an AVX-512 one), and a wider one than the CPU has is capped.
/// gemm's micro-kernels are chosen by the build instead: without dgn-core's `x86-v4` feature
/// they are AVX2 ([`crate::gemm_kernels`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// The crate's target baseline (SSE2 on x86-64).
    Baseline,
    /// AVX2.
    Avx2,
    /// AVX-512F.
    Avx512,
}

impl SimdLevel {
    /// Every level, narrowest first.
    pub const ALL: [SimdLevel; 3] = [Self::Baseline, Self::Avx2, Self::Avx512];

    /// `DGN_SIMD`'s spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
        }
    }

    /// The widest level this CPU runs.
    pub fn detected() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Self::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Self::Avx2;
            }
        }
        Self::Baseline
    }

    /// `DGN_SIMD`'s level, if it is set; an unknown value is an error naming the valid ones.
    pub fn from_env() -> Result<Option<Self>, String> {
        match std::env::var("DGN_SIMD") {
            Err(std::env::VarError::NotPresent) => Ok(None),
            Err(e) => Err(format!("DGN_SIMD: {e}")),
            Ok(v) => {
                Self::ALL.into_iter().find(|l| l.name() == v.trim()).map(Some).ok_or_else(|| {
                    format!("DGN_SIMD = {v:?}: expected one of baseline, avx2, avx512 (or unset)")
                })
            }
        }
    }
}

/// `0` = not forced, else `1 +` the level (already capped at the CPU's).
static FORCED: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);
/// `DGN_SIMD`'s level capped at the CPU's, read once.
static DEFAULT: std::sync::OnceLock<SimdLevel> = std::sync::OnceLock::new();

/// The level dgn-core's kernels run at now: [`force_simd`]'s, else `DGN_SIMD`'s (an unknown
/// value warns once and is ignored; the `dgn` binary refuses it at start-up), else the CPU's
/// best, never wider than the CPU's.
pub fn simd_level() -> SimdLevel {
    match FORCED.load(std::sync::atomic::Ordering::Relaxed) {
        0 => *DEFAULT.get_or_init(|| {
            let wanted = SimdLevel::from_env().unwrap_or_else(|e| {
                eprintln!("warning: {e}; using the CPU's best");
                None
            });
            wanted.unwrap_or(SimdLevel::Avx512).min(SimdLevel::detected())
        }),
        n => SimdLevel::ALL[(n - 1) as usize],
    }
}

/// Forces a level for the whole process, capped at the CPU's (`None`: back to the default).
/// For tests and benchmarks; since every level gives the same bits, other threads' results do
/// not change.
pub fn force_simd(level: Option<SimdLevel>) {
    let capped = level.map(|l| l.min(SimdLevel::detected()));
    let v = capped.map_or(0, |l| 1 + SimdLevel::ALL.iter().position(|&x| x == l).unwrap() as u8);
    FORCED.store(v, std::sync::atomic::Ordering::Relaxed);
}

/// Defines `fn $name` three times over: AVX-512 and AVX2 builds of the body, taken when
/// [`simd_level`] allows them and the CPU has them, and the baseline build. The bodies use no
/// FMA (Rust never contracts `a * b + c`) and reduce in [`LANES`] fixed lanes, so all three give
/// the same bits; the feature only widens the vectors.
macro_rules! simd_fn {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                use $crate::fused::kernels::SimdLevel;
                #[target_feature(enable = "avx512f")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx512($($arg: $ty),*) $(-> $ret)? { body($($arg),*) }
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? { body($($arg),*) }
                let level = $crate::fused::kernels::simd_level();
                if level >= SimdLevel::Avx512 && std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU has AVX-512F.
                    return unsafe { avx512($($arg),*) };
                }
                if level >= SimdLevel::Avx2 && std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2.
                    return unsafe { avx2($($arg),*) };
                }
            }
            body($($arg),*)
        }
    };
}

pub(crate) use simd_fn;

/// Reduction lanes: one AVX-512 register, two AVX2 ones.
const LANES: usize = 16;

#[inline(always)]
fn fold(acc: [f32; LANES]) -> f32 {
    // Pairwise halving, as a vector reduction does it.
    let mut v = acc;
    let mut n = LANES;
    while n > 1 {
        n /= 2;
        for l in 0..n {
            v[l] += v[l + n];
        }
    }
    v[0]
}

/// `Σ x` in `LANES` lanes.
#[inline(always)]
pub fn sum(x: &[f32]) -> f32 {
    let mut acc = [0f32; LANES];
    let mut chunks = x.chunks_exact(LANES);
    for c in &mut chunks {
        for l in 0..LANES {
            acc[l] += c[l];
        }
    }
    for (l, v) in chunks.remainder().iter().enumerate() {
        acc[l] += v;
    }
    fold(acc)
}

/// `Σ x·y` in `LANES` lanes.
#[inline(always)]
pub fn dot(x: &[f32], y: &[f32]) -> f32 {
    debug_assert_eq!(x.len(), y.len());
    let mut acc = [0f32; LANES];
    let mut cx = x.chunks_exact(LANES);
    let mut cy = y.chunks_exact(LANES);
    for (a, b) in (&mut cx).zip(&mut cy) {
        for l in 0..LANES {
            acc[l] += a[l] * b[l];
        }
    }
    for (l, (a, b)) in cx.remainder().iter().zip(cy.remainder()).enumerate() {
        acc[l] += a * b;
    }
    fold(acc)
}

/// burn's `LayerNorm` ε (`LayerNormConfig`'s default, which [`crate::nets::CriticEnsemble`] uses).
pub const LN_EPS: f32 = 1e-5;

simd_fn! {
/// One row of `relu(LN(z))`: overwrites `z` with `x̂ = (z − μ)/√(σ² + ε)`, writes
/// `a = max(γ x̂ + β, 0)`, returns `1/√(σ² + ε)` for the backward. burn's op order
/// (`burn-backend-0.22.1/src/backend/ops/modules/base.rs:983-1012`): mean, centre, mean of
/// squares of the centred values.
pub fn ln_relu_row(z: &mut [f32], gamma: &[f32], beta: &[f32], a: &mut [f32]) -> f32 {
    let h = z.len() as f32;
    let mean = sum(z) / h;
    z.iter_mut().for_each(|v| *v -= mean);
    let var = dot(z, z) / h;
    let rstd = 1.0 / (var + LN_EPS).sqrt();
    for (((x, o), g), b) in z.iter_mut().zip(a.iter_mut()).zip(gamma).zip(beta) {
        *x *= rstd;
        *o = (*g * *x + *b).max(0.0);
    }
    rstd
}
}

simd_fn! {
/// One row of `relu(z + b)` (no LayerNorm).
pub fn bias_relu_row(z: &[f32], bias: f32, a: &mut [f32]) {
    for (o, v) in a.iter_mut().zip(z) {
        *o = (*v + bias).max(0.0);
    }
}
}

simd_fn! {
/// Backward of one [`ln_relu_row`]: `d` holds `∂L/∂a` on entry and `∂L/∂z` on exit; `a` is the
/// row's output (its sign is the ReLU mask), `xhat` and `rstd` what the forward kept. Adds the
/// row's `∂L/∂γ = dy·x̂` and `∂L/∂β = dy` into `dgamma`, `dbeta`.
pub fn ln_relu_row_backward(
    d: &mut [f32],
    a: &[f32],
    xhat: &[f32],
    rstd: f32,
    gamma: &[f32],
    dgamma: &mut [f32],
    dbeta: &mut [f32],
) {
    let h = d.len();
    assert!(a.len() == h && xhat.len() == h && gamma.len() == h);
    assert!(dgamma.len() == h && dbeta.len() == h);
    let (mut sg, mut sgx) = ([0f32; LANES], [0f32; LANES]);
    // One block of LANES: separate passes over fixed-size arrays, which LLVM vectorises (one
    // loop with several outputs per lane stays scalar).
    #[inline(always)]
    fn block(
        d: &mut [f32; LANES],
        a: &[f32; LANES],
        x: &[f32; LANES],
        g: &[f32; LANES],
        dg: &mut [f32; LANES],
        db: &mut [f32; LANES],
        sg: &mut [f32; LANES],
        sgx: &mut [f32; LANES],
    ) {
        let mut v = [0f32; LANES];
        for l in 0..LANES {
            v[l] = if a[l] > 0.0 { d[l] } else { 0.0 };
        }
        for l in 0..LANES {
            dg[l] += v[l] * x[l];
            db[l] += v[l];
            v[l] *= g[l];
            sg[l] += v[l];
            sgx[l] += v[l] * x[l];
        }
        *d = v;
    }
    let full = h / LANES * LANES;
    let arr = |s: &[f32]| -> [f32; LANES] { s.try_into().unwrap() };
    for j0 in (0..full).step_by(LANES) {
        let r = j0..j0 + LANES;
        let mut dd = arr(&d[r.clone()]);
        let (mut dg, mut db) = (arr(&dgamma[r.clone()]), arr(&dbeta[r.clone()]));
        let (a, x, g) = (arr(&a[r.clone()]), arr(&xhat[r.clone()]), arr(&gamma[r.clone()]));
        block(&mut dd, &a, &x, &g, &mut dg, &mut db, &mut sg, &mut sgx);
        d[r.clone()].copy_from_slice(&dd);
        dgamma[r.clone()].copy_from_slice(&dg);
        dbeta[r].copy_from_slice(&db);
    }
    if full < h {
        // The tail, zero-padded: padded lanes have a = 0, so they add nothing.
        let n = h - full;
        let pad = |s: &[f32]| {
            let mut o = [0f32; LANES];
            o[..n].copy_from_slice(&s[full..]);
            o
        };
        let (mut dd, mut dg, mut db) = (pad(d), pad(dgamma), pad(dbeta));
        let (a, x, g) = (pad(a), pad(xhat), pad(gamma));
        block(&mut dd, &a, &x, &g, &mut dg, &mut db, &mut sg, &mut sgx);
        d[full..].copy_from_slice(&dd[..n]);
        dgamma[full..].copy_from_slice(&dg[..n]);
        dbeta[full..].copy_from_slice(&db[..n]);
    }
    let mean_g = fold(sg) / h as f32;
    let mean_gx = fold(sgx) / h as f32;
    for (v, x) in d.iter_mut().zip(xhat) {
        *v = rstd * (*v - mean_g - *x * mean_gx);
    }
}
}

simd_fn! {
/// Backward of one [`bias_relu_row`]: `d` holds `∂L/∂a` on entry and `∂L/∂z` on exit; returns
/// the row's `∂L/∂b = Σ ∂L/∂z`.
pub fn relu_row_backward(d: &mut [f32], a: &[f32]) -> f32 {
    d.iter_mut().zip(a).for_each(|(v, o)| {
        if *o <= 0.0 {
            *v = 0.0
        }
    });
    sum(d)
}
}

simd_fn! {
    /// `d = d·[a > 0]`: the ReLU's backward given its output `a`.
    pub fn relu_mask_row(d: &mut [f32], a: &[f32]) {
        d.iter_mut().zip(a).for_each(|(v, o)| {
            if *o <= 0.0 {
                *v = 0.0
            }
        });
    }
}

simd_fn! {
    /// `d = g·w`.
    pub fn scale_into(d: &mut [f32], g: f32, w: &[f32]) {
        d.iter_mut().zip(w).for_each(|(d, w)| *d = g * w);
    }
}

simd_fn! {
    /// `y += g·x`.
    pub fn axpy(y: &mut [f32], g: f32, x: &[f32]) {
        y.iter_mut().zip(x).for_each(|(y, x)| *y += g * x);
    }
}

simd_fn! {
    /// `Σ x·y` in `LANES` lanes, as a row kernel of its own.
    pub fn dot_row(x: &[f32], y: &[f32]) -> f32 {
        dot(x, y)
    }
}

/// A raw pointer that rayon tasks may share; each task writes a disjoint part of the buffer.
#[derive(Clone, Copy)]
pub struct SharedMut(pub *mut f32);
// SAFETY: the fused critic's tasks write pairwise-disjoint ranges (rows of one member, or
// column blocks of one member's weight gradient), and nothing reads them until the region ends.
unsafe impl Send for SharedMut {}
unsafe impl Sync for SharedMut {}

impl SharedMut {
    /// The pointer (a method, so closures capture the whole `Sync` wrapper, not the field).
    pub fn ptr(&self) -> *mut f32 {
        self.0
    }

    /// `len` elements from `offset`.
    ///
    /// # Safety
    /// The range must be in bounds and touched by no other task in the same parallel region.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn slice(&self, offset: usize, len: usize) -> &mut [f32] {
        std::slice::from_raw_parts_mut(self.0.add(offset), len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: u64, n: usize) -> Vec<f32> {
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (0..n)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
            })
            .collect()
    }

    /// Strided products against an f64 triple loop: plain, transposed lhs (the weight-gradient
    /// case `Xᵀ dZ`), transposed rhs (`dZ Wᵀ`) and accumulation.
    #[test]
    fn matmul_matches_f64_on_strided_views() {
        let (m, n, k) = (37, 29, 70);
        let a = lcg(1, m * k); // [m, k]
        let at = lcg(2, k * m); // [k, m], used as lhs transposed
        let b = lcg(3, k * n); // [k, n]
        let bt = lcg(4, n * k); // [n, k], used as rhs transposed
        let naive = |l: &dyn Fn(usize, usize) -> f32, r: &dyn Fn(usize, usize) -> f32| {
            let mut out = vec![0f64; m * n];
            for i in 0..m {
                for j in 0..n {
                    out[i * n + j] = (0..k).map(|p| l(i, p) as f64 * r(p, j) as f64).sum();
                }
            }
            out
        };
        let check = |got: &[f32], want: &[f64]| {
            for (g, w) in got.iter().zip(want) {
                assert!((*g as f64 - w).abs() <= 1e-5 * (1.0 + w.abs()), "{g} vs {w}");
            }
        };
        let mut dst = vec![0f32; m * n];
        unsafe { matmul(m, n, k, dst.as_mut_ptr(), n, false, a.as_ptr(), k, 1, b.as_ptr(), n, 1) };
        check(&dst, &naive(&|i, p| a[i * k + p], &|p, j| b[p * n + j]));
        unsafe {
            matmul(m, n, k, dst.as_mut_ptr(), n, false, at.as_ptr(), 1, m, bt.as_ptr(), 1, k)
        };
        check(&dst, &naive(&|i, p| at[p * m + i], &|p, j| bt[j * k + p]));
        let before: Vec<f64> = dst.iter().map(|v| *v as f64).collect();
        unsafe { matmul(m, n, k, dst.as_mut_ptr(), n, true, a.as_ptr(), k, 1, b.as_ptr(), n, 1) };
        let plus = naive(&|i, p| a[i * k + p], &|p, j| b[p * n + j]);
        let want: Vec<f64> = before.iter().zip(&plus).map(|(x, y)| x + y).collect();
        check(&dst, &want);
    }

    #[test]
    fn lane_sums_match_f64() {
        for n in [0, 1, 7, 8, 9, 256, 1023] {
            let x = lcg(n as u64, n);
            let y = lcg(n as u64 + 100, n);
            let s: f64 = x.iter().map(|v| *v as f64).sum();
            let d: f64 = x.iter().zip(&y).map(|(a, b)| *a as f64 * *b as f64).sum();
            assert!((sum(&x) as f64 - s).abs() <= 1e-5 * (1.0 + s.abs()), "n {n}");
            assert!((dot(&x, &y) as f64 - d).abs() <= 1e-5 * (1.0 + d.abs()), "n {n}");
        }
    }

    /// The LayerNorm row against its definition in f64, and its backward against central finite
    /// differences of `L = Σ c·relu(γ x̂ + β)` in f64.
    #[test]
    fn ln_relu_row_forward_and_backward_match_f64() {
        let h = 19;
        let z0: Vec<f32> = lcg(7, h).iter().map(|v| 3.0 * v + 0.5).collect();
        let gamma: Vec<f32> = lcg(8, h).iter().map(|v| 1.0 + 0.5 * v).collect();
        let beta: Vec<f32> = lcg(9, h).iter().map(|v| 0.3 * v).collect();
        let c = lcg(10, h);
        let f64_forward = |z: &[f64]| -> Vec<f64> {
            let n = z.len() as f64;
            let mu = z.iter().sum::<f64>() / n;
            let var = z.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n;
            let r = 1.0 / (var + LN_EPS as f64).sqrt();
            z.iter()
                .zip(&gamma)
                .zip(&beta)
                .map(|((v, g), b)| (*g as f64 * (v - mu) * r + *b as f64).max(0.0))
                .collect()
        };
        let z64: Vec<f64> = z0.iter().map(|v| *v as f64).collect();
        let want = f64_forward(&z64);
        let mut z = z0.clone();
        let mut a = vec![0f32; h];
        let rstd = ln_relu_row(&mut z, &gamma, &beta, &mut a);
        for (g, w) in a.iter().zip(&want) {
            assert!((*g as f64 - w).abs() < 1e-6, "{g} vs {w}");
        }
        assert!(a.contains(&0.0) && a.iter().any(|v| *v > 0.0), "mask is mixed");
        let mut d = c.clone();
        let (mut dg, mut db) = (vec![0f32; h], vec![0f32; h]);
        ln_relu_row_backward(&mut d, &a, &z, rstd, &gamma, &mut dg, &mut db);
        let loss =
            |z: &[f64]| -> f64 { f64_forward(z).iter().zip(&c).map(|(a, c)| a * *c as f64).sum() };
        let eps = 1e-6;
        for j in 0..h {
            let (mut p, mut m) = (z64.clone(), z64.clone());
            p[j] += eps;
            m[j] -= eps;
            let fd = (loss(&p) - loss(&m)) / (2.0 * eps);
            assert!((d[j] as f64 - fd).abs() < 1e-4, "dz[{j}] {} vs {fd}", d[j]);
        }
        // dβ = c·mask, dγ = c·mask·x̂.
        for j in 0..h {
            let mask = if a[j] > 0.0 { 1.0 } else { 0.0 };
            assert_eq!(db[j], c[j] * mask);
            assert!((dg[j] - c[j] * mask * z[j]).abs() < 1e-6);
        }
        // Mean subtraction: ∂L/∂z sums to zero over the row.
        assert!(sum(&d).abs() < 1e-5);
    }
}
