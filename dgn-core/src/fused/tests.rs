//! The fused critic against burn's autodiff on the same [`CriticEnsemble`], the reference path.

use burn::module::{Module, Param};
use burn::tensor::{Distribution, Tensor};

use super::*;
use crate::nets::CriticEnsembleConfig;
use crate::tensors::matrix;

/// Relative tolerance of a gradient tensor: `max |fused − burn| ≤ TOL · max |burn|` (measured
/// ≤ 3.8e-7 on every tensor of the test below). Both sum
/// the same products in f32 in different orders (GEMM blocking, 8-lane row reductions).
const GRAD_TOL: f32 = 2e-6;

fn critic(members: usize, d_in: usize, hidden: usize, layers: usize, ln: bool) -> CriticEnsemble {
    let ad = Device::flex().autodiff();
    ad.seed(11);
    let mut c = CriticEnsembleConfig::new(d_in - 3, 3)
        .with_members(members)
        .with_hidden(hidden)
        .with_num_layers(layers)
        .with_layer_norm(ln)
        .init(&ad);
    // Non-trivial biases and LayerNorm affine parameters, so every gradient term is exercised.
    for layer in c.hidden.iter_mut().chain(std::iter::once(&mut c.head)) {
        let dims = layer.bias.dims();
        layer.bias = Param::from_tensor(Tensor::random(dims, Distribution::Normal(0.0, 0.5), &ad));
    }
    for norm in &mut c.norms {
        norm.gamma =
            Param::from_tensor(Tensor::random([hidden], Distribution::Normal(1.0, 0.3), &ad));
        norm.beta =
            Some(Param::from_tensor(Tensor::random([hidden], Distribution::Normal(0.0, 0.3), &ad)));
    }
    c
}

fn inputs(b: usize, d_in: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
    let dev = Device::flex();
    dev.seed(seed);
    let x = host(Tensor::<2>::random([b, d_in], Distribution::Normal(0.0, 1.0), &dev));
    let y = host(Tensor::<1>::random([b], Distribution::Normal(0.0, 1.0), &dev));
    (x, y)
}

/// burn's gradient of every parameter after `loss.backward()`, in [`FusedCritic::param_ranges`]
/// order (hidden biases absent from the graph count as 0).
fn burn_grads(c: &CriticEnsemble, loss: Tensor<1>) -> Vec<Vec<f32>> {
    let grads = loss.backward();
    let g3 = |p: &Param<Tensor<3>>| {
        p.grad(&grads).map(host).unwrap_or_else(|| vec![0.0; p.shape().num_elements()])
    };
    let g1 = |p: &Param<Tensor<1>>| host(p.grad(&grads).expect("LayerNorm grad"));
    let mut out = Vec::new();
    for layer in &c.hidden {
        out.push(g3(&layer.weight));
        out.push(g3(&layer.bias));
    }
    for norm in &c.norms {
        out.push(g1(&norm.gamma));
        out.push(g1(norm.beta.as_ref().unwrap()));
    }
    out.push(g3(&c.head.weight));
    out.push(g3(&c.head.bias));
    out
}

fn max_abs(v: &[f32]) -> f32 {
    v.iter().fold(0f32, |a, x| a.max(x.abs()))
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold(0f32, |m, (x, y)| m.max((x - y).abs()))
}

/// The critic loss and the gradient of every parameter equal burn autodiff's on the module,
/// with and without LayerNorm, at sizes that leave partial row and column blocks (batch 100,
/// hidden 70). With LayerNorm the hidden biases' exact gradient is 0: the fused path gives 0, and
/// burn's is rounding noise far below the other gradients.
#[test]
fn gradients_match_burn_autodiff_for_every_parameter() {
    for ln in [true, false] {
        let (m, d_in, h, layers, b) = (3, 11, 70, 3, 100);
        let c = critic(m, d_in, h, layers, ln);
        let (x, y) = inputs(b, d_in, 5);
        let ad = Device::flex().autodiff();
        let q = c.forward_input(matrix(&x, b, d_in, &ad));
        let target = matrix(&y, 1, b, &ad).expand([m, b]);
        let loss = (q - target).square().sum_dim(0).mean();
        let burn_loss = host(loss.clone().detach())[0] as f64;
        let reference = burn_grads(&c, loss);

        let mut f = FusedCritic::from_modules(&c, &c, AdamHyper::with_epsilon(1e-8)).unwrap();
        let step = f.loss_and_grad(&x, &y);
        assert!(
            (step.loss - burn_loss).abs() <= 1e-5 * burn_loss.abs(),
            "{} vs {burn_loss}",
            step.loss
        );
        let weight_scale = max_abs(&reference[0]);
        for ((name, range), want) in f.param_ranges().into_iter().zip(&reference) {
            let got = &f.grad()[range];
            let diff = max_diff(got, want);
            if ln && name.starts_with("hidden.") && name.ends_with(".bias") {
                assert!(got.iter().all(|g| *g == 0.0), "{name}: {got:?}");
                assert!(max_abs(want) <= 1e-4 * weight_scale, "ln {ln} {name}: burn {want:?}");
                continue;
            }
            let scale = max_abs(want);
            assert!(scale > 0.0, "ln {ln} {name}: zero reference gradient");
            assert!(diff <= GRAD_TOL * scale, "ln {ln} {name}: max diff {diff} vs scale {scale}");
        }
    }
}

/// TD3's actor objective `−mean min_k Qₖ(s, a)`: its value and `∂L/∂a` equal burn's.
#[test]
fn action_gradient_of_the_min_q_matches_burn() {
    let (m, d_in, h, b) = (5, 10, 48, 90);
    let c = critic(m, d_in, h, 3, true);
    let (x, _) = inputs(b, d_in, 6);
    let obs_dim = d_in - 3;
    let ad = Device::flex().autodiff();
    let obs: Vec<f32> = x.chunks(d_in).flat_map(|r| r[..obs_dim].to_vec()).collect();
    let act: Vec<f32> = x.chunks(d_in).flat_map(|r| r[obs_dim..].to_vec()).collect();
    let a = matrix(&act, b, 3, &ad).require_grad();
    let loss = -c.valid().forward(matrix(&obs, b, obs_dim, &ad), a.clone()).min_dim(0).mean();
    let burn_loss = host(loss.clone().detach())[0] as f64;
    let want = host(a.grad(&loss.backward()).unwrap());

    let mut f = FusedCritic::from_modules(&c, &c, AdamHyper::with_epsilon(1e-8)).unwrap();
    let (got_loss, got) = f.min_q_loss_and_input_grad(&x, b, obs_dim);
    assert!(
        (got_loss - burn_loss).abs() <= 1e-5 * burn_loss.abs().max(1e-3),
        "{got_loss} vs {burn_loss}"
    );
    let scale = max_abs(&want);
    assert!(scale > 0.0);
    assert!(max_diff(&got, &want) <= GRAD_TOL * scale, "{} vs {scale}", max_diff(&got, &want));
}

/// Selected target members give burn's forward rows, in the drawn order; the module round trip
/// is exact.
#[test]
fn q_values_and_module_round_trip() {
    let c = critic(5, 9, 40, 2, true);
    let (x, _) = inputs(70, 9, 8);
    let plain = Device::flex();
    let want = host(c.valid().forward_input(matrix(&x, 70, 9, &plain))); // [5, 70]
    let mut f = FusedCritic::from_modules(&c, &c.valid(), AdamHyper::with_epsilon(1e-8)).unwrap();
    let got = f.q_values(Params::Target, &[4, 1], &x, 70);
    for (slot, k) in [4usize, 1].iter().enumerate() {
        for r in 0..70 {
            let (g, w) = (got[slot * 70 + r], want[k * 70 + r]);
            assert!((g - w).abs() <= 1e-5 * w.abs().max(1.0), "member {k} row {r}: {g} vs {w}");
        }
    }
    let back = f.to_module(Params::Online, &plain);
    let again = FusedCritic::from_modules(&back, &back, AdamHyper::with_epsilon(1e-8)).unwrap();
    assert_eq!(again.p.online, f.p.online);
    assert_eq!(back.num_params(), f.num_params());
}

/// Task boundaries do not depend on the pool: one and two threads give the same bits.
#[test]
fn one_and_two_threads_give_identical_updates() {
    let c = critic(5, 12, 96, 3, true);
    let (x, y) = inputs(256, 12, 9);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut f = FusedCritic::from_modules(&c, &c, AdamHyper::with_epsilon(1e-8)).unwrap();
            let losses: Vec<f64> = (0..3).map(|_| f.update(&x, &y, 1e-3, 0.01).loss).collect();
            let (_, da) = f.min_q_loss_and_input_grad(&x, 256, 9);
            (losses, f.p.online.clone(), f.p.target.clone(), da)
        })
    };
    assert!(run(1) == run(2));
}

/// The Adam state survives a save/load round trip, and foreign or mismatched files are refused
/// with the file named.
#[test]
fn adam_state_round_trip_and_bad_files() {
    let c = critic(2, 6, 16, 1, true);
    let (x, y) = inputs(20, 6, 10);
    let mut f = FusedCritic::from_modules(&c, &c, AdamHyper::with_epsilon(1e-8)).unwrap();
    f.update(&x, &y, 1e-3, 0.01);
    let dir = std::env::temp_dir().join(format!("dgn-fused-adam-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("critic_adam.bin");
    f.save_adam(&path).unwrap();
    let mut g = FusedCritic::from_modules(&c, &c, AdamHyper::with_epsilon(1e-8)).unwrap();
    g.load_adam(&path).unwrap();
    assert_eq!(g.p.adam, f.p.adam);
    assert_eq!(g.p.adam.step, 1);

    let other = critic(2, 6, 17, 1, true);
    let mut h = FusedCritic::from_modules(&other, &other, AdamHyper::with_epsilon(1e-8)).unwrap();
    let err = h.load_adam(&path).unwrap_err();
    assert!(err.contains("critic_adam.bin") && err.contains("parameters"), "{err}");
    std::fs::write(&path, b"not an adam file at all").unwrap();
    let err = g.load_adam(&path).unwrap_err();
    assert!(err.contains("not a fused-learner Adam state"), "{err}");
    let err = g.load_adam(&dir.join("missing.bin")).unwrap_err();
    assert!(err.contains("missing.bin"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every SIMD level of dgn-core's own kernels gives the same bits (issue 24's forced AVX2 path):
/// three critic updates with and without LayerNorm (hidden 40 leaves a tail of every lane
/// block), the input gradient, and three actor steps, at each level this CPU runs, against the
/// baseline build. One test forces the level for the whole process, so the levels are taken in
/// turn here and nowhere else; other tests in this binary see the same bits either way.
#[test]
fn every_simd_level_gives_the_same_bits() {
    use super::actor::FusedActor;
    use super::kernels::{force_simd, SimdLevel};
    use crate::nets::ActorConfig;
    let levels: Vec<SimdLevel> =
        SimdLevel::ALL.into_iter().filter(|&l| l <= SimdLevel::detected()).collect();
    let ad = Device::flex().autodiff();
    ad.seed(5);
    let actor = ActorConfig::new(9, 4).with_hidden(40).init(&ad);
    let (obs, _) = inputs(150, 9, 3);
    let (d_mu, _) = inputs(150, 4, 4);
    let run = |level: SimdLevel| {
        force_simd(Some(level));
        assert_eq!(super::kernels::simd_level(), level);
        let mut out = Vec::new();
        for ln in [true, false] {
            let c = critic(3, 13, 40, 2, ln);
            let (x, y) = inputs(150, 13, 9);
            let mut f = FusedCritic::from_modules(&c, &c, AdamHyper::with_epsilon(1e-8)).unwrap();
            let losses: Vec<f64> = (0..3).map(|_| f.update(&x, &y, 1e-3, 0.01).loss).collect();
            let (_, da) = f.min_q_loss_and_input_grad(&x, 150, 10);
            out.push((losses, f.p.online.clone(), f.p.target.clone(), da));
        }
        let mut a =
            FusedActor::from_modules(&actor, &actor, AdamHyper::with_epsilon(1e-8)).unwrap();
        for _ in 0..3 {
            a.forward(Params::Online, &obs, 150);
            a.step(&obs, &d_mu, 1e-3, 0.01);
        }
        let mu = a.forward(Params::Target, &obs, 150);
        force_simd(None);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let critics: Vec<_> = out
            .iter()
            .map(|(l, on, tg, da)| {
                (l.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), bits(on), bits(tg), bits(da))
            })
            .collect();
        (critics, bits(&mu))
    };
    let baseline = run(SimdLevel::Baseline);
    for &level in &levels[1..] {
        assert!(run(level) == baseline, "{} differs from the baseline build", level.name());
    }
    eprintln!("compared {:?} against the baseline", &levels[1..]);
    // A level wider than the CPU's is capped, never run.
    force_simd(Some(SimdLevel::Avx512));
    assert_eq!(super::kernels::simd_level(), SimdLevel::detected());
    force_simd(None);
}
