//! `dgn bench learner`: the learner's update rates on Lift's dimensions (57-D state, 7-D action),
//! measured exactly as a run performs them: critic steps (TD target with target smoothing and the
//! 2-of-5 min, the summed ensemble loss, Adam, Polyak), actor steps (through the frozen critic,
//! Adam, Polyak), and one DGN refit (deltas over the demos + 2 AdamW epochs). Batches are random;
//! `tools/bench_torch_learner.py` times the same computation in PyTorch.
//!
//! On a GPU (`--device cuda[:N]`) the learner runs as in a run on that device: burn's learner
//! on the GPU, batches copied from host memory per update, the actor's batch-1 forward and DGN
//! on the host copy. Every timed update reads its loss back, which waits for the GPU, so the
//! rates are of finished work.

use std::time::Instant;

use dgn_core::advanced::dgn::DataGuidedNoise;
use dgn_core::advanced::replay::Batch;
use dgn_core::advanced::rng::{stream_rng, with_burn_rng, Stream};
use dgn_core::advanced::td3::Td3Agent;
use dgn_core::{Compute, DgnConfig, Learner, Preset, Td3Config, Trajectory};
use rand::RngExt;

#[derive(Debug, Clone, serde::Serialize)]
pub struct LearnerBench {
    pub framework: String,
    /// `cpu` or `cuda:N`: where the learner ran.
    pub device: String,
    /// The GPU's name (`cuDeviceGetName`), on a GPU.
    pub gpu: Option<String>,
    pub preset: String,
    /// `fused` or `burn` (`td3.learner`).
    pub learner: String,
    /// gemm's micro-kernels ([`dgn_core::gemm_kernels`]) and the level of dgn-core's own
    /// kernels ([`dgn_core::simd_kernels`], `DGN_SIMD`).
    pub gemm_kernels: String,
    pub simd: String,
    pub threads: usize,
    pub batch: usize,
    pub critic_params: usize,
    pub actor_params: usize,
    pub critic_updates_per_s: f64,
    /// GEMM FLOPs of one critic update ([`critic_update_flop`]), in GFLOP.
    pub critic_update_gflop: f64,
    /// `critic_update_gflop × critic_updates_per_s`: the GEMM throughput the update sustains.
    pub critic_gflop_per_s: f64,
    pub actor_updates_per_s: f64,
    /// One `rl_train` call (5 critic + 1 actor update): what two env steps cost in learning.
    pub rl_train_ms: f64,
    /// A DGN refit over `refit_pairs` demo pairs (2 epochs of batch 128).
    pub refit_ms: f64,
    pub refit_pairs: usize,
    /// Batch-1 deterministic actor forward (the rollout path).
    pub act_us: f64,
}

fn random_batch(n: usize, obs: usize, act: usize, k: u64) -> Batch {
    let mut rng = stream_rng(0, Stream::Update, k);
    let mut v = |m: usize| (0..m).map(|_| rng.random_range(-1.0f32..1.0)).collect::<Vec<_>>();
    Batch {
        size: n,
        obs: v(n * obs),
        actions: v(n * act),
        rewards: v(n),
        bootstrap: vec![0.97; n],
        next_obs: v(n * obs),
    }
}

/// Multiply-add FLOPs (2 per MAC) of the GEMMs in one critic update at batch `b`: the forward
/// of `m` members, the backward (weight gradients everywhere, input gradients except at the
/// first layer), and the TD target's forward of `k` target members. The per-member forward is
/// `P = i·h + (L−1)·h² + h` MACs per row; element-wise work and the target actor are not counted.
/// `tools/bench_torch_learner.py` counts the same.
pub fn critic_update_flop(b: usize, i: usize, h: usize, layers: usize, m: usize, k: usize) -> f64 {
    let p = (i * h + (layers - 1) * h * h + h) as f64;
    let (b, m, k) = (b as f64, m as f64, k as f64);
    2.0 * b * (m * p + m * (2.0 * p - (i * h) as f64) + k * p)
}

/// What to time: the nets, the learner and where it runs.
#[derive(Debug, Clone, Copy)]
pub struct BenchSpec {
    pub preset: Preset,
    /// On a GPU the fused learner (CPU code) gives way to burn's, as in a run.
    pub learner: Learner,
    pub device: Compute,
    pub iters: usize,
    pub warmup: usize,
    /// Recorded only (the caller sizes the thread pool).
    pub threads: usize,
}

/// Times `iters` of each update after `warmup` untimed ones. `Err`: the device cannot be used
/// (the message names the missing feature or library).
pub fn bench_learner(spec: BenchSpec) -> Result<LearnerBench, String> {
    use dgn_core::advanced::burn::module::Module;
    let BenchSpec { preset, iters, warmup, threads, .. } = spec;
    let (gpu_device, gpu) = spec.device.probe().map_err(|e| e.to_string())?;
    let learner = if spec.device.is_gpu() { Learner::Burn } else { spec.learner };
    let (obs, act) = (57, 7);
    let nets = dgn_core::advanced::nets::NetsConfig::preset(preset, obs, act);
    let device = dgn_core::advanced::host_device().autodiff();
    let cfg = Td3Config { learner, ..Td3Config::default() };
    // Built on the host and moved, as `dgn_core::train` does.
    let agent = with_burn_rng(&device, 0, || Td3Agent::new(cfg.clone(), &nets, &device));
    let mut agent = agent.moved(&nets, &gpu_device)?;
    let batches: Vec<Batch> = (0..4).map(|k| random_batch(cfg.batch_size, obs, act, k)).collect();
    let mut rng = stream_rng(0, Stream::Update, 99);
    for i in 0..warmup {
        agent.update_critic(&batches[i % 4], &mut rng);
        agent.update_actor(&batches[i % 4], &mut rng);
    }
    let t0 = Instant::now();
    for i in 0..iters {
        agent.update_critic(&batches[i % 4], &mut rng);
    }
    let critic_s = t0.elapsed().as_secs_f64() / iters as f64;
    let t0 = Instant::now();
    for i in 0..iters {
        agent.update_actor(&batches[i % 4], &mut rng);
    }
    let actor_s = t0.elapsed().as_secs_f64() / iters as f64;
    let s1: Vec<f32> = batches[0].obs[..obs].to_vec();
    let t0 = Instant::now();
    for _ in 0..200 {
        std::hint::black_box(agent.act_mean(&s1, 1));
    }
    let act_us = 1e6 * t0.elapsed().as_secs_f64() / 200.0;

    // 50 demos of 57 steps ≈ the default Lift dataset (2830 pairs).
    let demos: Vec<Trajectory> = (0..50)
        .map(|k| {
            let b = random_batch(57, obs, act, 100 + k);
            let mut t = Trajectory::new(obs, act);
            for i in 0..57 {
                t.push(&b.obs[i * obs..(i + 1) * obs], &b.actions[i * act..(i + 1) * act], 0.0);
            }
            t
        })
        .collect();
    let mut dgn = with_burn_rng(&device, 1, || {
        DataGuidedNoise::new(DgnConfig::default(), &nets.cov, &nets.global_cov, &demos, &device)
    });
    let mut refit_rng = stream_rng(0, Stream::Refit, 0);
    dgn.refit(agent.actor_eval(), &mut refit_rng);
    let reps = 3;
    let t0 = Instant::now();
    for _ in 0..reps {
        dgn.refit(agent.actor_eval(), &mut refit_rng);
    }
    let refit_ms = 1e3 * t0.elapsed().as_secs_f64() / reps as f64;
    let c = &nets.critic;
    let gflop = 1e-9
        * critic_update_flop(
            cfg.batch_size,
            c.obs_dim + c.action_dim,
            c.hidden,
            c.num_layers,
            c.members,
            cfg.target_subset,
        );
    let backend = if spec.device.is_gpu() { "cuda" } else { "flex" };
    Ok(LearnerBench {
        framework: format!("burn 0.22.1 ({backend})"),
        device: spec.device.name(),
        gpu: gpu.map(|g| g.name),
        preset: format!("{preset:?}").to_lowercase(),
        learner: format!("{learner:?}").to_lowercase(),
        gemm_kernels: dgn_core::gemm_kernels().into(),
        simd: dgn_core::simd_kernels().into(),
        critic_update_gflop: gflop,
        critic_gflop_per_s: gflop / critic_s,
        threads,
        batch: cfg.batch_size,
        critic_params: agent.critic_online().num_params(),
        actor_params: agent.actor_online().num_params(),
        critic_updates_per_s: 1.0 / critic_s,
        actor_updates_per_s: 1.0 / actor_s,
        rl_train_ms: 1e3 * (5.0 * critic_s + actor_s),
        refit_ms,
        refit_pairs: dgn.pairs(),
        act_us,
    })
}
