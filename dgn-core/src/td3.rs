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

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::nets::{Actor, CriticEnsemble, NetsConfig};
use crate::replay::{Batch, EpisodeReplay};
use crate::rng::fill_normal;
use crate::tensors::{host, matrix, scalar, vector};

/// Executed actions stay strictly inside `(−1, 1)` (`ibrl_utils.py:107-110`).
pub const ACTION_LIMIT: f64 = 1.0 - 1e-6;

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

/// The TD3/RLPD learner: online nets on an autodiff device, targets on its plain inner device.
pub struct Td3Agent {
    pub cfg: Td3Config,
    pub actor: Actor,
    pub critic: CriticEnsemble,
    pub actor_target: Actor,
    pub critic_target: CriticEnsemble,
    pub actor_opt: ModuleOptimizer,
    pub critic_opt: ModuleOptimizer,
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
        Self {
            actor_target: actor.valid(),
            critic_target: critic.valid(),
            actor_eval: actor.valid(),
            actor,
            critic,
            actor_opt: adam.init(),
            critic_opt: adam.init(),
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

    /// Clipped Gaussian noise for `rows × action_dim` actions.
    fn smoothing_noise(&self, rng: &mut impl Rng, rows: usize) -> Vec<f32> {
        let mut z = vec![0f32; rows * self.action_dim];
        fill_normal(rng, &mut z);
        let (s, c) = (self.cfg.smoothing_std as f32, self.cfg.smoothing_clip as f32);
        z.iter_mut().for_each(|x| *x = (*x * s).clamp(-c, c));
        z
    }

    /// The TD target `y = Rₙ + bootstrap · min_{j∈K} Q̄ⱼ(s', a')` on the plain device, with one
    /// random subset `K` for the whole batch (`critic.py:269-277`).
    pub fn td_target(&self, b: &Batch, rng: &mut impl Rng) -> Tensor<1> {
        let n = b.size;
        let next = matrix(&b.next_obs, n, self.obs_dim, &self.plain);
        let noise = matrix(&self.smoothing_noise(rng, n), n, self.action_dim, &self.plain);
        let subset = choose_subset(rng, self.critic_target.members(), self.cfg.target_subset);
        let idx = Tensor::<1, Int>::from_data(
            TensorData::new(subset, [self.cfg.target_subset]),
            &self.plain,
        );
        let a_next =
            (self.actor_target.forward(next.clone()) + noise).clamp(-ACTION_LIMIT, ACTION_LIMIT);
        // Only the drawn members are evaluated: [K, n].
        let q_next = self.critic_target.select_members(idx).forward(next, a_next);
        let q_min = q_next.min_dim(0).reshape([n]);
        vector(&b.rewards, &self.plain) + vector(&b.bootstrap, &self.plain) * q_min
    }

    /// One critic step on `b`; returns `(loss, mean Q)`.
    pub fn update_critic(&mut self, b: &Batch, rng: &mut impl Rng) -> (f64, f64) {
        let n = b.size;
        let y = self.td_target(b, rng);
        let obs = matrix(&b.obs, n, self.obs_dim, &self.device);
        let act = matrix(&b.actions, n, self.action_dim, &self.device);
        let q = self.critic.forward(obs, act); // [M, n]
        let [m, _] = q.dims();
        let q_mean = scalar(q.clone().detach().mean());
        let target =
            Tensor::<1>::from_data(y.into_data(), &self.device).unsqueeze::<2>().expand([m, n]);
        // Σ over members, mean over the batch (`q_agent.py:469-473`).
        let loss = (q - target).square().sum_dim(0).mean();
        let loss_value = scalar(loss.clone().detach());
        let grads = GradientsParams::from_grads(loss.backward(), &self.critic);
        let critic = std::mem::replace(&mut self.critic, self.critic_target.clone());
        self.critic = self.critic_opt.step(self.cfg.critic_lr, critic, grads);
        let target = std::mem::replace(&mut self.critic_target, self.critic.valid());
        self.critic_target = crate::polyak::soft_update(target, &self.critic, self.cfg.tau);
        (loss_value, q_mean)
    }

    /// One actor step on `b`: `−mean min_j Qⱼ(s, clamp_ST(μ(s) + ε))`, through a detached critic
    /// so only the actor gets gradients.
    pub fn update_actor(&mut self, b: &Batch, rng: &mut impl Rng) -> f64 {
        let n = b.size;
        let obs = matrix(&b.obs, n, self.obs_dim, &self.device);
        let noise = matrix(&self.smoothing_noise(rng, n), n, self.action_dim, &self.device);
        let a = self.actor.forward(obs.clone()) + noise;
        // Straight-through clamp: the forward value is clamped, the gradient passes unchanged.
        let a = a.clone() + (a.clone().clamp(-ACTION_LIMIT, ACTION_LIMIT) - a).detach();
        let loss = -self.critic.valid().forward(obs, a).min_dim(0).mean();
        let loss_value = scalar(loss.clone().detach());
        let grads = GradientsParams::from_grads(loss.backward(), &self.actor);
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
        let mut rng = stream_rng(1, Stream::Update, 77);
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
        let ag = agent();
        let b = batch(16);
        let mut r1 = stream_rng(5, Stream::Update, 0);
        let y = host(ag.td_target(&b, &mut r1));
        // Replay the same draws: smoothing noise first, then the subset.
        let mut r2 = stream_rng(5, Stream::Update, 0);
        let noise = ag.smoothing_noise(&mut r2, 16);
        let subset = choose_subset(&mut r2, 5, 2);
        assert!(noise.iter().all(|x| x.abs() <= 0.3 + 1e-7));
        let plain = Device::flex();
        let next = matrix(&b.next_obs, 16, 4, &plain);
        let a = (ag.actor_target.forward(next.clone()) + matrix(&noise, 16, 2, &plain))
            .clamp(-ACTION_LIMIT, ACTION_LIMIT);
        let q = host(ag.critic_target.forward(next, a)); // [5, 16]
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
        let q_before = host(ag.critic.valid().forward(
            matrix(&b.obs, 64, 4, &Device::flex()),
            matrix(&b.actions, 64, 2, &Device::flex()),
        ));
        let mu_before = ag.act_mean(&b.obs, 64);
        ag.update_actor(&b, &mut rng);
        let q_after = host(ag.critic.valid().forward(
            matrix(&b.obs, 64, 4, &Device::flex()),
            matrix(&b.actions, 64, 2, &Device::flex()),
        ));
        assert_eq!(q_before, q_after, "the actor step must not change the critic");
        assert_ne!(mu_before, ag.act_mean(&b.obs, 64));
    }
}
