//! The RL base of DGN: TD3 with a REDQ-style critic ensemble and RLPD's 50/50 demo batches, as
//! the official code runs it (`QAgent`, `rl/q_agent.py`; digest §2). DGN changes only the
//! exploration noise ([`crate::exploration`]); everything here is shared with the RLPD baseline.
//!
//! One `rl_train` call, every `update_every = 2` env steps (`train_rl.py:470-473, 530-545`):
//!
//! ```text
//! for k in 1..=5:                                 # num_critic_update, each on a fresh batch
//!     B ← 128 online/replay + 128 demo transitions
//!     a' = clamp(μ̄(s') + clip(N(0, 0.1²), ±0.3), ±(1−1e-6))      # target policy smoothing
//!     y  = Rₙ + bootstrap · min_{j ∈ K} Q̄ⱼ(s', a'),  K = random 2 of 5 target critics
//!     L_Q = mean_B Σ_{j=1..5} (Qⱼ(s, a) − y)²;  Adam step;  Q̄ ← (1−τ) Q̄ + τ Q
//! on the last batch:
//!     ã = clamp_ST(μ(s) + clip(N(0, 0.1²), ±0.3))
//!     L_π = −mean_B min_{j=1..5} Qⱼ(s, ã);  Adam step;  μ̄ ← (1−τ) μ̄ + τ μ
//! ```

use std::path::Path;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::store::ModuleRecord;
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::fused::adam::AdamHyper;
use crate::fused::{FusedCritic, Params};
use crate::nets::{Actor, CriticEnsemble, CriticEnsembleConfig, NetsConfig};
use crate::replay::{Batch, EpisodeReplay};
use crate::rng::fill_normal;
use crate::tensors::{host, matrix, scalar};

/// Executed actions stay strictly inside `(−1, 1)` (`ibrl_utils.py:107-110`).
pub const ACTION_LIMIT: f64 = 1.0 - 1e-6;

/// Which implementation trains the critic ensemble. Both compute the same update; they differ
/// at rounding level (tested in `fused::tests` and below).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CriticPath {
    /// Hand-written forward/backward, Adam and Polyak on flat buffers ([`crate::fused`]).
    #[default]
    Fused,
    /// burn's autodiff and burn-optim's Adam on the [`CriticEnsemble`] module: the reference.
    Burn,
}

/// Every TD3/RLPD hyper-parameter, with the official defaults (`q_agent.py:20-49`,
/// `train_rl.py:20-121` and the state YAMLs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Td3Config {
    /// Actor Adam learning rate.
    pub actor_lr: f64,
    /// Critic Adam learning rate.
    pub critic_lr: f64,
    /// Adam ε; PyTorch's default, not burn's 1e-5.
    pub adam_eps: f64,
    /// Polyak rate of both targets (`critic_target_tau`).
    pub tau: f64,
    /// Minibatch size.
    pub batch_size: usize,
    /// Env steps between `rl_train` calls.
    pub update_every: u64,
    /// Critic updates per call; the actor is updated once, on the last batch.
    pub num_critic_update: usize,
    /// Target critics the bootstrap minimises over (`num_k`).
    pub target_subset: usize,
    /// Std of the target-smoothing and actor-loss noise (the constant `stddev` schedule).
    pub smoothing_std: f64,
    /// Clip of that noise (`stddev_clip`).
    pub smoothing_clip: f64,
    /// Fraction of each batch from the main replay; the rest comes from the frozen demo buffer
    /// (`mix_rl_rate`; 1 = no demo buffer).
    pub mix_rate: f64,
    /// How the critic is trained: `"fused"` (fast) or `"burn"` (the reference).
    pub critic_path: CriticPath,
}

impl Default for Td3Config {
    fn default() -> Self {
        Self {
            actor_lr: 1e-4,
            critic_lr: 1e-4,
            adam_eps: 1e-8,
            tau: 0.01,
            batch_size: 256,
            update_every: 2,
            num_critic_update: 5,
            target_subset: 2,
            smoothing_std: 0.1,
            smoothing_clip: 0.3,
            mix_rate: 0.5,
            critic_path: CriticPath::Fused,
        }
    }
}

/// Means over the updates of one `rl_train` call.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UpdateStats {
    pub critic_loss: f64,
    pub actor_loss: f64,
    /// Mean online `Q(s, a)` over members and batch.
    pub q_mean: f64,
}

/// The critic ensemble, its target and its optimiser, on one of the two [`CriticPath`]s.
#[allow(clippy::large_enum_variant)] // one per agent; the fused state is boxed for its buffers
pub enum Critic {
    /// Online module on the autodiff device, target on its plain inner device.
    Burn {
        online: CriticEnsemble,
        target: CriticEnsemble,
        opt: ModuleOptimizer,
    },
    Fused(Box<FusedCritic>),
}

/// Checkpoint files of the critic. The parameters are burn records on both paths; the Adam
/// state is burn's record or the fused path's own file.
const CRITIC_FILE: &str = "critic.bpk";
const CRITIC_TARGET_FILE: &str = "critic_target.bpk";
const BURN_OPTIM_FILE: &str = "critic_optim.bpk";
const FUSED_ADAM_FILE: &str = "critic_adam.bin";

/// The TD3/RLPD learner: online nets on an autodiff device, targets on its plain inner device.
pub struct Td3Agent {
    pub cfg: Td3Config,
    pub actor: Actor,
    pub critic: Critic,
    pub actor_target: Actor,
    pub actor_opt: ModuleOptimizer,
    /// Detached copy of `actor` for rollouts and targets, refreshed after every actor step.
    actor_eval: Actor,
    device: Device,
    plain: Device,
    obs_dim: usize,
    action_dim: usize,
}

impl Td3Agent {
    /// Fresh nets (the device's RNG, see [`Device::seed`], initialises them); targets start as
    /// copies of the online nets.
    pub fn new(cfg: Td3Config, nets: &NetsConfig, device: &Device) -> Self {
        let device = if device.is_autodiff() { device.clone() } else { device.clone().autodiff() };
        let actor = nets.actor.init(&device);
        let critic = nets.critic.init(&device);
        Self::from_parts(cfg, actor, critic, &device)
    }

    /// An agent around given online nets (targets copied from them); used by checkpoints and by
    /// warm-started baselines.
    pub fn from_parts(
        cfg: Td3Config,
        actor: Actor,
        critic: CriticEnsemble,
        device: &Device,
    ) -> Self {
        let adam = AdamConfig::new().with_epsilon(cfg.adam_eps as f32);
        let (obs_dim, action_dim) = actor.dims();
        let plain = device.clone().inner();
        let critic = match cfg.critic_path {
            CriticPath::Burn => {
                Critic::Burn { target: critic.valid(), online: critic, opt: adam.init() }
            }
            CriticPath::Fused => {
                let hyper = AdamHyper::with_epsilon(cfg.adam_eps as f32);
                let fused = FusedCritic::from_modules(&critic, &critic, hyper)
                    .expect("CriticEnsembleConfig builds a structure the fused path supports");
                Critic::Fused(Box::new(fused))
            }
        };
        Self {
            actor_target: actor.valid(),
            actor_eval: actor.valid(),
            actor,
            critic,
            actor_opt: adam.init(),
            cfg,
            device: device.clone(),
            plain,
            obs_dim,
            action_dim,
        }
    }

    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The deterministic policy `μ(s) = tanh(…)` (no dropout, no noise), as used for evaluation,
    /// for DGN's deltas and as the exploration mean.
    pub fn actor_eval(&self) -> &Actor {
        &self.actor_eval
    }

    /// `μ(s)` of a batch of host states.
    pub fn act_mean(&self, obs: &[f32], rows: usize) -> Vec<f32> {
        host(self.actor_eval.forward(matrix(obs, rows, self.obs_dim, &self.plain)))
    }

    /// Rebuilds the detached actor copy after the online actor was replaced (checkpoint load).
    pub fn refresh_eval(&mut self) {
        self.actor_eval = self.actor.valid();
    }

    /// The online critic as a module on the plain device (a copy on the fused path).
    pub fn critic_online(&self) -> CriticEnsemble {
        match &self.critic {
            Critic::Burn { online, .. } => online.valid(),
            Critic::Fused(f) => f.to_module(Params::Online, &self.plain),
        }
    }

    /// The target critic as a module on the plain device (a copy on the fused path).
    pub fn critic_target(&self) -> CriticEnsemble {
        match &self.critic {
            Critic::Burn { target, .. } => target.clone(),
            Critic::Fused(f) => f.to_module(Params::Target, &self.plain),
        }
    }

    /// Clipped Gaussian noise for `rows × action_dim` actions.
    fn smoothing_noise(&self, rng: &mut impl Rng, rows: usize) -> Vec<f32> {
        let mut z = vec![0f32; rows * self.action_dim];
        fill_normal(rng, &mut z);
        let (s, c) = (self.cfg.smoothing_std as f32, self.cfg.smoothing_clip as f32);
        z.iter_mut().for_each(|x| *x = (*x * s).clamp(-c, c));
        z
    }

    /// The TD target `y = Rₙ + bootstrap · min_{j∈K} Q̄ⱼ(s', a')`, with one random subset `K`
    /// for the whole batch (`critic.py:269-277`). Only the drawn members are evaluated: the
    /// official code evaluates all 5 and indexes; the values are the same, at 2/5 of the work.
    pub fn td_target(&mut self, b: &Batch, rng: &mut impl Rng) -> Vec<f32> {
        let n = b.size;
        let next = matrix(&b.next_obs, n, self.obs_dim, &self.plain);
        let noise = matrix(&self.smoothing_noise(rng, n), n, self.action_dim, &self.plain);
        let subset = choose_subset(rng, self.critic.members(), self.cfg.target_subset);
        let a_next =
            (self.actor_target.forward(next.clone()) + noise).clamp(-ACTION_LIMIT, ACTION_LIMIT);
        let q_next = match &mut self.critic {
            Critic::Burn { target, .. } => {
                let k = subset.len();
                let idx = Tensor::<1, Int>::from_data(TensorData::new(subset, [k]), &self.plain);
                host(target.select_members(idx).forward(next, a_next))
            }
            Critic::Fused(f) => {
                let x = concat_rows(&b.next_obs, self.obs_dim, &host(a_next), self.action_dim);
                let members: Vec<usize> = subset.iter().map(|&k| k as usize).collect();
                f.q_values(Params::Target, &members, &x, n)
            }
        }; // [K, n]
        (0..n)
            .map(|i| {
                let q_min = q_next.iter().skip(i).step_by(n).fold(f32::INFINITY, |a, &q| a.min(q));
                b.rewards[i] + b.bootstrap[i] * q_min
            })
            .collect()
    }

    /// One critic step on `b`; returns `(loss, mean Q)`.
    pub fn update_critic(&mut self, b: &Batch, rng: &mut impl Rng) -> (f64, f64) {
        let n = b.size;
        let y = self.td_target(b, rng);
        let (lr, tau) = (self.cfg.critic_lr, self.cfg.tau);
        match &mut self.critic {
            Critic::Burn { online, target, opt } => {
                let obs = matrix(&b.obs, n, self.obs_dim, &self.device);
                let act = matrix(&b.actions, n, self.action_dim, &self.device);
                let q = online.forward(obs, act); // [M, n]
                let [m, _] = q.dims();
                let q_mean = scalar(q.clone().detach().mean());
                let y = matrix(&y, 1, n, &self.device).expand([m, n]);
                // Σ over members, mean over the batch (`q_agent.py:469-473`).
                let loss = (q - y).square().sum_dim(0).mean();
                let loss_value = scalar(loss.clone().detach());
                let grads = GradientsParams::from_grads(loss.backward(), online);
                let stepped = opt.step(lr, std::mem::replace(online, target.clone()), grads);
                *online = stepped;
                let old = std::mem::replace(target, online.valid());
                *target = crate::polyak::soft_update(old, online, tau);
                (loss_value, q_mean)
            }
            Critic::Fused(f) => {
                let x = concat_rows(&b.obs, self.obs_dim, &b.actions, self.action_dim);
                let step = f.update(&x, &y, lr, tau);
                (step.loss, step.q_mean)
            }
        }
    }

    /// One actor step on `b`: `−mean min_j Qⱼ(s, clamp_ST(μ(s) + ε))`, through a frozen critic
    /// so only the actor gets gradients.
    pub fn update_actor(&mut self, b: &Batch, rng: &mut impl Rng) -> f64 {
        let n = b.size;
        let obs = matrix(&b.obs, n, self.obs_dim, &self.device);
        let noise = matrix(&self.smoothing_noise(rng, n), n, self.action_dim, &self.device);
        let a = self.actor.forward(obs.clone()) + noise;
        let (loss_value, grads) = match &mut self.critic {
            Critic::Burn { online, .. } => {
                // Straight-through clamp: the forward value is clamped, the gradient passes
                // unchanged.
                let a = a.clone() + (a.clone().clamp(-ACTION_LIMIT, ACTION_LIMIT) - a).detach();
                let loss = -online.valid().forward(obs, a).min_dim(0).mean();
                (scalar(loss.clone().detach()), loss.backward())
            }
            Critic::Fused(f) => {
                // The critic gives ∂L/∂a at the clamped actions; the straight-through clamp
                // passes it to the unclamped ones, and `Σ a·∂L/∂a` carries it into the actor.
                let lim = ACTION_LIMIT as f32;
                let clamped: Vec<f32> =
                    host(a.clone()).iter().map(|v| v.clamp(-lim, lim)).collect();
                let x = concat_rows(&b.obs, self.obs_dim, &clamped, self.action_dim);
                let (loss, da) = f.min_q_loss_and_input_grad(&x, n, self.obs_dim);
                let da = matrix(&da, n, self.action_dim, &self.device);
                (loss, (a * da).sum().backward())
            }
        };
        let grads = GradientsParams::from_grads(grads, &self.actor);
        let actor = std::mem::replace(&mut self.actor, self.actor_eval.clone());
        self.actor = self.actor_opt.step(self.cfg.actor_lr, actor, grads);
        self.actor_eval = self.actor.valid();
        let target = std::mem::replace(&mut self.actor_target, self.actor_eval.clone());
        self.actor_target = crate::polyak::soft_update(target, &self.actor, self.cfg.tau);
        loss_value
    }

    /// One `rl_train` call: `num_critic_update` critic steps on fresh mixed batches, then one
    /// actor step on the last batch.
    pub fn rl_train(
        &mut self,
        replay: &EpisodeReplay,
        demos: Option<&EpisodeReplay>,
        rng: &mut impl Rng,
        batch: &mut Batch,
    ) -> UpdateStats {
        let mut stats = UpdateStats::default();
        let k = self.cfg.num_critic_update;
        for _ in 0..k {
            replay.sample_mixed(demos, self.cfg.mix_rate, rng, self.cfg.batch_size, batch);
            let (loss, q) = self.update_critic(batch, rng);
            stats.critic_loss += loss / k as f64;
            stats.q_mean += q / k as f64;
        }
        stats.actor_loss = self.update_actor(batch, rng);
        stats
    }

    /// Writes the critic's parameters and Adam state into checkpoint directory `dir`.
    pub fn save_critic(&self, dir: &Path) -> Result<(), String> {
        let rec = |f: &'static str| move |e: burn::store::RecordError| format!("{f}: {e}");
        self.critic_online().save_file(dir.join(CRITIC_FILE)).map_err(rec(CRITIC_FILE))?;
        self.critic_target()
            .save_file(dir.join(CRITIC_TARGET_FILE))
            .map_err(rec(CRITIC_TARGET_FILE))?;
        match &self.critic {
            Critic::Burn { opt, .. } => {
                opt.save(dir.join(BURN_OPTIM_FILE)).map_err(rec(BURN_OPTIM_FILE))
            }
            Critic::Fused(f) => f
                .save_adam(&dir.join(FUSED_ADAM_FILE))
                .map_err(|e| format!("{FUSED_ADAM_FILE}: {e}")),
        }
    }

    /// Loads what [`save_critic`](Self::save_critic) wrote (the online critic is `critic.bpk`,
    /// passed to [`from_parts`](Self::from_parts) by the caller): the target and the Adam state.
    /// A checkpoint of the other [`CriticPath`] is refused with the setting that reads it.
    pub fn load_critic_state(
        &mut self,
        dir: &Path,
        cfg: &CriticEnsembleConfig,
    ) -> Result<(), String> {
        let target = cfg
            .init(&self.plain)
            .try_load_record(
                ModuleRecord::load(dir.join(CRITIC_TARGET_FILE))
                    .map_err(|e| format!("{CRITIC_TARGET_FILE}: {e}"))?,
            )
            .map_err(|e| format!("{CRITIC_TARGET_FILE}: {e}"))?;
        let other = |file: &str, path: &str| {
            format!(
                "{file} is missing: this checkpoint's critic was trained with td3.critic_path = \
                 \"{path}\" (its Adam state is in {}); resume it with --set td3.critic_path={path}",
                if path == "burn" { BURN_OPTIM_FILE } else { FUSED_ADAM_FILE }
            )
        };
        match &mut self.critic {
            Critic::Burn { target: t, opt, .. } => {
                if !dir.join(BURN_OPTIM_FILE).exists() && dir.join(FUSED_ADAM_FILE).exists() {
                    return Err(other(BURN_OPTIM_FILE, "fused"));
                }
                *t = target;
                let old = std::mem::replace(opt, AdamConfig::new().init());
                *opt = old
                    .load(dir.join(BURN_OPTIM_FILE))
                    .map_err(|e| format!("{BURN_OPTIM_FILE}: {e}"))?;
            }
            Critic::Fused(f) => {
                if !dir.join(FUSED_ADAM_FILE).exists() && dir.join(BURN_OPTIM_FILE).exists() {
                    return Err(other(FUSED_ADAM_FILE, "burn"));
                }
                f.set_target(&target)?;
                f.load_adam(&dir.join(FUSED_ADAM_FILE))?;
            }
        }
        Ok(())
    }
}

/// Rows `[a_i, b_i]` of two row-major matrices with `da` and `db` columns.
fn concat_rows(a: &[f32], da: usize, b: &[f32], db: usize) -> Vec<f32> {
    a.chunks_exact(da)
        .zip(b.chunks_exact(db))
        .flat_map(|(x, y)| x.iter().chain(y).copied())
        .collect()
}

impl Critic {
    /// Ensemble members.
    pub fn members(&self) -> usize {
        match self {
            Critic::Burn { target, .. } => target.members(),
            Critic::Fused(f) => f.shape().members,
        }
    }
}

/// `k` distinct members of `0..m`, uniformly (`np.random.choice(m, k, replace=False)`).
pub fn choose_subset(rng: &mut impl Rng, m: usize, k: usize) -> Vec<i64> {
    assert!(k >= 1 && k <= m, "target subset {k} of {m} critics");
    let mut all: Vec<i64> = (0..m as i64).collect();
    for i in 0..k {
        let j = rng.random_range(i..m);
        all.swap(i, j);
    }
    all.truncate(k);
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream_rng, Stream};

    fn agent() -> Td3Agent {
        agent_with(Td3Config::default())
    }

    fn agent_with(cfg: Td3Config) -> Td3Agent {
        let dev = Device::flex().autodiff();
        let mut nets = NetsConfig::cpu(4, 2);
        nets.actor.hidden = 16;
        nets.critic.hidden = 16;
        crate::rng::with_burn_rng(&dev, 9, || Td3Agent::new(cfg, &nets, &dev))
    }

    fn batch(n: usize) -> Batch {
        batch_k(n, 77)
    }

    fn batch_k(n: usize, k: u64) -> Batch {
        let mut rng = stream_rng(1, Stream::Update, k);
        let mut v = |k: usize| (0..k).map(|_| rng.random_range(-1.0f32..1.0)).collect::<Vec<_>>();
        Batch {
            size: n,
            obs: v(4 * n),
            actions: v(2 * n),
            rewards: v(n),
            bootstrap: (0..n).map(|i| if i % 3 == 0 { 0.0 } else { 0.97 }).collect(),
            next_obs: v(4 * n),
        }
    }

    /// `y = R + bootstrap · min over one random pair of target critics`, the pair shared by the
    /// batch, at smoothed target actions.
    #[test]
    fn td_target_is_the_min_of_a_random_two_of_five_targets() {
        let mut ag = agent();
        let b = batch(16);
        let mut r1 = stream_rng(5, Stream::Update, 0);
        let y = ag.td_target(&b, &mut r1);
        // Replay the same draws: smoothing noise first, then the subset.
        let mut r2 = stream_rng(5, Stream::Update, 0);
        let noise = ag.smoothing_noise(&mut r2, 16);
        let subset = choose_subset(&mut r2, 5, 2);
        assert!(noise.iter().all(|x| x.abs() <= 0.3 + 1e-7));
        let plain = Device::flex();
        let next = matrix(&b.next_obs, 16, 4, &plain);
        let a = (ag.actor_target.forward(next.clone()) + matrix(&noise, 16, 2, &plain))
            .clamp(-ACTION_LIMIT, ACTION_LIMIT);
        let q = host(ag.critic_target().forward(next, a)); // [5, 16]
        let mut differs_from_min5 = false;
        for i in 0..16 {
            let pair = q[subset[0] as usize * 16 + i].min(q[subset[1] as usize * 16 + i]);
            let all = (0..5).map(|k| q[k * 16 + i]).fold(f32::INFINITY, f32::min);
            differs_from_min5 |= (pair - all).abs() > 1e-6;
            let want = b.rewards[i] + b.bootstrap[i] * pair;
            assert!((y[i] - want).abs() < 1e-5, "row {i}: {} vs {want}", y[i]);
        }
        assert!(differs_from_min5, "the subset min should differ from the min over all 5");
    }

    #[test]
    fn subsets_are_distinct_and_uniform() {
        let mut rng = stream_rng(2, Stream::Update, 2);
        let mut counts = [[0usize; 5]; 5];
        let n = 20_000;
        for _ in 0..n {
            let s = choose_subset(&mut rng, 5, 2);
            assert_ne!(s[0], s[1]);
            let (i, j) = (s[0].min(s[1]) as usize, s[0].max(s[1]) as usize);
            counts[i][j] += 1;
        }
        // Each of the 10 pairs has p = 0.1: 5 standard errors = 5·√(0.09/n) ≈ 0.0106.
        for (i, row) in counts.iter().enumerate() {
            for (j, c) in row.iter().enumerate().skip(i + 1) {
                let p = *c as f64 / n as f64;
                assert!((p - 0.1).abs() < 0.0106, "pair ({i},{j}): {p}");
            }
        }
    }

    /// Critic steps lower the TD loss on a fixed batch (at a raised learning rate, so that 30
    /// steps suffice); the actor step changes the actor and not the critic.
    #[test]
    fn updates_learn_and_touch_only_their_own_net() {
        let mut ag = agent_with(Td3Config { critic_lr: 3e-3, ..Default::default() });
        let b = batch(64);
        let mut rng = stream_rng(0, Stream::Update, 0);
        let (first, _) = ag.update_critic(&b, &mut rng);
        let mut last = first;
        for _ in 0..30 {
            last = ag.update_critic(&b, &mut stream_rng(0, Stream::Update, 0)).0;
        }
        assert!(last < 0.5 * first, "critic loss {first} → {last}");
        let q_before = host(ag.critic_online().forward(
            matrix(&b.obs, 64, 4, &Device::flex()),
            matrix(&b.actions, 64, 2, &Device::flex()),
        ));
        let mu_before = ag.act_mean(&b.obs, 64);
        ag.update_actor(&b, &mut rng);
        let q_after = host(ag.critic_online().forward(
            matrix(&b.obs, 64, 4, &Device::flex()),
            matrix(&b.actions, 64, 2, &Device::flex()),
        ));
        assert_eq!(q_before, q_after, "the actor step must not change the critic");
        assert_ne!(mu_before, ag.act_mean(&b.obs, 64));
    }

    /// The two critic paths train alike: 300 critic steps with an actor step after every fifth
    /// (one init, one RNG stream, fixed batches, the official learning rates) give the same
    /// critic and actor losses and mean Q within `TOL` relative. Measured: ≤ 1e-7 for the first
    /// ~190 steps, then a step to ~1e-6 (a ReLU or min-member flip from rounding), worst 3.1e-5
    /// (critic loss) and 6.0e-5 (actor loss). At 10× the learning rates the same flip comes at
    /// ~140 steps and the runs drift apart (loss 5e-4, Q 1.5 % by step 205): chaotic amplification
    /// of rounding, which is
    /// why this test uses the official rates.
    #[test]
    fn fused_and_burn_critic_paths_agree_over_300_updates() {
        const TOL: f64 = 2e-4;
        let mk = |critic_path| agent_with(Td3Config { critic_path, ..Default::default() });
        let (mut fused, mut burn) = (mk(CriticPath::Fused), mk(CriticPath::Burn));
        let batches: Vec<Batch> = (0..4).map(|k| batch_k(64, k)).collect();
        let (mut rf, mut rb) = (stream_rng(3, Stream::Update, 0), stream_rng(3, Stream::Update, 0));
        let (mut worst_c, mut worst_a) = (0f64, 0f64);
        let (mut first, mut last) = (0.0, 0.0);
        for i in 0..300 {
            let b = &batches[i % 4];
            let (lf, qf) = fused.update_critic(b, &mut rf);
            let (lb, qb) = burn.update_critic(b, &mut rb);
            worst_c = worst_c.max((lf - lb).abs() / lb.abs());
            assert!((qf - qb).abs() <= TOL * qb.abs().max(1.0), "step {i}: Q {qf} vs {qb}");
            if i == 0 {
                first = lb;
            }
            last = lb;
            if i % 5 == 4 {
                let (af, ab) = (fused.update_actor(b, &mut rf), burn.update_actor(b, &mut rb));
                worst_a = worst_a.max((af - ab).abs() / ab.abs().max(1e-3));
            }
        }
        assert!(worst_c <= TOL && worst_a <= TOL, "critic {worst_c:.2e}, actor {worst_a:.2e}");
        assert!(last < 0.5 * first, "the critics learned: {first} → {last}");
    }
}
