//! GFLOP/s of single-threaded `gemm` on the fused critic's shapes (row-major, as it calls them).
//! `cargo run -p dgn-core --release --example gemm_shapes`
use std::time::Instant;

use dgn_core::advanced::fused::kernels::matmul;

fn main() {
    // (m, n, k, lhs transposed, rhs transposed)
    let shapes = [
        (128, 256, 256, false, false, "fwd hidden  x·W"),
        (256, 256, 256, false, false, "fwd hidden, 256 rows"),
        (128, 256, 64, false, false, "fwd first   x·W"),
        (256, 128, 256, true, false, "dW = aᵀ·dz (128 cols)"),
        (256, 256, 256, true, false, "dW = aᵀ·dz (256 cols)"),
        (128, 256, 256, false, true, "da = dz·Wᵀ"),
        (1024, 1024, 1024, false, false, "1024³"),
    ];
    for (m, n, k, lt, rt, name) in shapes {
        let a: Vec<f32> = (0..m * k).map(|i| (i % 7) as f32 * 0.1).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i % 5) as f32 * 0.1).collect();
        let mut c = vec![0f32; m * n];
        let (lrs, lcs) = if lt { (1, m) } else { (k, 1) };
        let (rrs, rcs) = if rt { (1, k) } else { (n, 1) };
        let reps = (2e9 / (2.0 * (m * n * k) as f64)).max(3.0) as usize;
        let run = |c: &mut Vec<f32>| unsafe {
            matmul(m, n, k, c.as_mut_ptr(), n, false, a.as_ptr(), lrs, lcs, b.as_ptr(), rrs, rcs)
        };
        run(&mut c);
        let t = Instant::now();
        for _ in 0..reps {
            run(&mut c);
        }
        let s = t.elapsed().as_secs_f64() / reps as f64;
        println!("{name:<24} {m:>4}×{n:>4}×{k:>4}: {:6.1} GFLOP/s", 2e-9 * (m * n * k) as f64 / s);
    }
}
