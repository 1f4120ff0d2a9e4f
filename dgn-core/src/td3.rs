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

use crate::fused::actor::FusedActor;
use crate::fused::adam::AdamHyper;
use crate::fused::{FusedCritic, Params};
use crate::nets::{Actor, CriticEnsemble, NetsConfig};
use crate::replay::{Batch, EpisodeReplay};
use crate::rng::fill_normal;
use crate::tensors::{host, matrix, scalar};

/// Executed actions stay strictly inside `(−1, 1)` (`ibrl_utils.py:107-110`).
pub const ACTION_LIMIT: f64 = 1.0 - 1e-6;

/// Which implementation trains the critic ensemble and the actor. Both compute the same updates;
/// they differ at rounding level (tested in `fused::tests`, `fused::actor` and below).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Learner {
    /// Hand-written forward/backward, Adam and Polyak on flat buffers ([`crate::fused`]). An
    /// actor with dropout (IBRL's) stays on burn.
    #[default]
    Fused,
    /// burn's autodiff and burn-optim's Adam on the modules: the reference.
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
    /// How the critic and the actor are trained: `"fused"` (fast) or `"burn"` (the reference).
    pub learner: Learner,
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
            learner: Learner::Fused,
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

/// The critic ensemble, its target and its optimiser, on one of the two [`Learner`]s.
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

/// The actor, its target and its optimiser, on one of the two [`Learner`]s.
#[allow(clippy::large_enum_variant)]
pub enum Policy {
    /// Online module on the autodiff device, target on its plain inner device.
    Burn {
        online: Actor,
        target: Actor,
        opt: ModuleOptimizer,
    },
    Fused(Box<FusedActor>),
}

/// A checkpoint's files for one net: parameters as burn records on both learners, the Adam state
/// as burn's record or the fused learner's own file.
struct NetFiles {
    online: &'static str,
    target: &'static str,
    burn_optim: &'static str,
    fused_adam: &'static str,
}

const CRITIC_FILES: NetFiles = NetFiles {
    online: "critic.bpk",
    target: "critic_target.bpk",
    burn_optim: "critic_optim.bpk",
    fused_adam: "critic_adam.bin",
};
const ACTOR_FILES: NetFiles = NetFiles {
    online: "actor.bpk",
    target: "actor_target.bpk",
    burn_optim: "actor_optim.bpk",
    fused_adam: "actor_adam.bin",
};

impl NetFiles {
    /// Refuses a checkpoint written by the other learner, naming the setting that reads it.
    fn check(&self, dir: &Path, fused: bool) -> Result<(), String> {
        let (want, other, name) = if fused {
            (self.fused_adam, self.burn_optim, "burn")
        } else {
            (self.burn_optim, self.fused_adam, "fused")
        };
        if !dir.join(want).exists() && dir.join(other).exists() {
            return Err(format!(
                "{want} is missing: this checkpoint was trained with td3.learner = \"{name}\" \
                 (its Adam state is {other}); to resume it, set learner = \"{name}\" under \
                 [td3] in the run's config.toml"
            ));
        }
        Ok(())
    }
}

/// Replaces `opt` by the optimiser state in `dir/file` (a burn record), the error naming `file`.
pub fn reload_optimizer(opt: &mut ModuleOptimizer, dir: &Path, file: &str) -> Result<(), String> {
    let old = std::mem::replace(opt, AdamConfig::new().init());
    *opt = old.load(dir.join(file)).map_err(|e| format!("{file}: {e}"))?;
    Ok(())
}

fn record_err(file: &'static str) -> impl Fn(burn::store::RecordError) -> String {
    move |e| format!("{file}: {e}")
}

/// The TD3/RLPD learner: online nets on an autodiff device, targets on its plain inner device.
pub struct Td3Agent {
    pub cfg: Td3Config,
    pub actor: Policy,
    pub critic: Critic,
    /// Plain-device copy of the online actor for rollouts and DGN's deltas, refreshed after
    /// every actor step.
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
        let hyper = AdamHyper::with_epsilon(cfg.adam_eps as f32);
        let (obs_dim, action_dim) = actor.dims();
        let plain = device.clone().inner();
        let fused = cfg.learner == Learner::Fused;
        let critic = if fused {
            let f = FusedCritic::from_modules(&critic, &critic, hyper)
                .expect("CriticEnsembleConfig builds a structure the fused learner supports");
            Critic::Fused(Box::new(f))
        } else {
            Critic::Burn { target: critic.valid(), online: critic, opt: adam.init() }
        };
        let actor_eval = actor.valid();
        // An actor the fused learner does not cover (dropout) stays on burn.
        let actor = match fused.then(|| FusedActor::from_modules(&actor, &actor, hyper)) {
            Some(Ok(f)) => Policy::Fused(Box::new(f)),
            _ => Policy::Burn { target: actor.valid(), online: actor, opt: adam.init() },
        };
        Self { actor, critic, actor_eval, cfg, device: device.clone(), plain, obs_dim, action_dim }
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

    /// Rebuilds the plain actor copy from the online actor (after a step or a checkpoint load).
    pub fn refresh_eval(&mut self) {
        self.actor_eval = self.actor_online();
    }

    /// The online actor as a module on the plain device (a copy on the fused learner).
    pub fn actor_online(&self) -> Actor {
        match &self.actor {
            Policy::Burn { online, .. } => online.valid(),
            Policy::Fused(f) => f.to_module(Params::Online, &self.plain),
        }
    }

    /// The target actor as a module on the plain device (a copy on the fused learner).
    pub fn actor_target(&self) -> Actor {
        match &self.actor {
            Policy::Burn { target, .. } => target.clone(),
            Policy::Fused(f) => f.to_module(Params::Target, &self.plain),
        }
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
        let noise = self.smoothing_noise(rng, n);
        let subset = choose_subset(rng, self.critic.members(), self.cfg.target_subset);
        let mu_next = match &mut self.actor {
            Policy::Burn { target, .. } => {
                host(target.forward(matrix(&b.next_obs, n, self.obs_dim, &self.plain)))
            }
            Policy::Fused(f) => f.forward(Params::Target, &b.next_obs, n),
        };
        let lim = ACTION_LIMIT as f32;
        let a_next: Vec<f32> =
            mu_next.iter().zip(&noise).map(|(m, z)| (m + z).clamp(-lim, lim)).collect();
        let q_next = match &mut self.critic {
            Critic::Burn { target, .. } => {
                let k = subset.len();
                let idx = Tensor::<1, Int>::from_data(TensorData::new(subset, [k]), &self.plain);
                let next = matrix(&b.next_obs, n, self.obs_dim, &self.plain);
                let a_next = matrix(&a_next, n, self.action_dim, &self.plain);
                host(target.select_members(idx).forward(next, a_next))
            }
            Critic::Fused(f) => {
                let x = concat_rows(&b.next_obs, self.obs_dim, &a_next, self.action_dim);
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
        let noise = self.smoothing_noise(rng, n);
        let (lr, tau, lim) = (self.cfg.actor_lr, self.cfg.tau, ACTION_LIMIT as f32);
        // The critic's ∂L/∂a at the clamped actions; the straight-through clamp passes it to the
        // unclamped ones (fused critic only).
        let critic_grad = |critic: &mut Critic, a: &[f32]| -> (f64, Vec<f32>) {
            let Critic::Fused(c) = critic else {
                unreachable!("burn critic is differentiated by burn")
            };
            let clamped: Vec<f32> = a.iter().map(|v| v.clamp(-lim, lim)).collect();
            let x = concat_rows(&b.obs, self.obs_dim, &clamped, self.action_dim);
            c.min_q_loss_and_input_grad(&x, n, self.obs_dim)
        };
        let loss = match &mut self.actor {
            Policy::Fused(f) => {
                let mu = f.forward(Params::Online, &b.obs, n);
                let a: Vec<f32> = mu.iter().zip(&noise).map(|(m, z)| m + z).collect();
                let (loss, da) = critic_grad(&mut self.critic, &a);
                f.step(&b.obs, &da, lr, tau);
                loss
            }
            Policy::Burn { online, target, opt } => {
                let obs = matrix(&b.obs, n, self.obs_dim, &self.device);
                let a =
                    online.forward(obs.clone()) + matrix(&noise, n, self.action_dim, &self.device);
                let (loss, grads) = match &mut self.critic {
                    Critic::Burn { online: q, .. } => {
                        // Straight-through clamp: the forward value is clamped, the gradient
                        // passes unchanged.
                        let a =
                            a.clone() + (a.clone().clamp(-ACTION_LIMIT, ACTION_LIMIT) - a).detach();
                        let loss = -q.valid().forward(obs, a).min_dim(0).mean();
                        (scalar(loss.clone().detach()), loss.backward())
                    }
                    critic => {
                        // `Σ a·∂L/∂a` carries the critic's gradient into the actor.
                        let (loss, da) = critic_grad(critic, &host(a.clone()));
                        let da = matrix(&da, n, self.action_dim, &self.device);
                        (loss, (a * da).sum().backward())
                    }
                };
                let grads = GradientsParams::from_grads(grads, &*online);
                let stepped = opt.step(lr, std::mem::replace(online, target.clone()), grads);
                *online = stepped;
                let old = std::mem::replace(target, online.valid());
                *target = crate::polyak::soft_update(old, &*online, tau);
                loss
            }
        };
        self.refresh_eval();
        loss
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

    /// Writes the actor's and the critic's parameters, targets and Adam states into checkpoint
    /// directory `dir` (the file names are in `ACTOR_FILES` and `CRITIC_FILES`).
    pub fn save_nets(&self, dir: &Path) -> Result<(), String> {
        let (a, c) = (&ACTOR_FILES, &CRITIC_FILES);
        self.actor_online().save_file(dir.join(a.online)).map_err(record_err(a.online))?;
        self.actor_target().save_file(dir.join(a.target)).map_err(record_err(a.target))?;
        self.critic_online().save_file(dir.join(c.online)).map_err(record_err(c.online))?;
        self.critic_target().save_file(dir.join(c.target)).map_err(record_err(c.target))?;
        let io = |f: &'static str| move |e: std::io::Error| format!("{f}: {e}");
        match &self.actor {
            Policy::Burn { opt, .. } => {
                opt.save(dir.join(a.burn_optim)).map_err(record_err(a.burn_optim))?
            }
            Policy::Fused(f) => f.save_adam(&dir.join(a.fused_adam)).map_err(io(a.fused_adam))?,
        }
        match &self.critic {
            Critic::Burn { opt, .. } => {
                opt.save(dir.join(c.burn_optim)).map_err(record_err(c.burn_optim))
            }
            Critic::Fused(f) => f.save_adam(&dir.join(c.fused_adam)).map_err(io(c.fused_adam)),
        }
    }

    /// Loads what [`save_nets`](Self::save_nets) wrote besides the online nets (`actor.bpk` and
    /// `critic.bpk`, which the caller passes to [`from_parts`](Self::from_parts)): the targets
    /// and the Adam states. A checkpoint of the other [`Learner`] is refused with the setting
    /// that reads it.
    pub fn load_nets_state(&mut self, dir: &Path, nets: &NetsConfig) -> Result<(), String> {
        let load = |f: &'static str| ModuleRecord::load(dir.join(f)).map_err(record_err(f));
        let reload = |opt: &mut ModuleOptimizer, f: &str| reload_optimizer(opt, dir, f);
        let (a, c) = (&ACTOR_FILES, &CRITIC_FILES);
        let actor_target = nets
            .actor
            .init(&self.plain)
            .try_load_record(load(a.target)?)
            .map_err(record_err(a.target))?;
        match &mut self.actor {
            Policy::Burn { target, opt, .. } => {
                a.check(dir, false)?;
                *target = actor_target;
                reload(opt, a.burn_optim)?;
            }
            Policy::Fused(f) => {
                a.check(dir, true)?;
                f.set_target(&actor_target)?;
                f.load_adam(&dir.join(a.fused_adam))?;
            }
        }
        let critic_target = nets
            .critic
            .init(&self.plain)
            .try_load_record(load(c.target)?)
            .map_err(record_err(c.target))?;
        match &mut self.critic {
            Critic::Burn { target, opt, .. } => {
                c.check(dir, false)?;
                *target = critic_target;
                reload(opt, c.burn_optim)?;
            }
            Critic::Fused(f) => {
                c.check(dir, true)?;
                f.set_target(&critic_target)?;
                f.load_adam(&dir.join(c.fused_adam))?;
            }
        }
        self.refresh_eval();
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
        let a = (ag.actor_target().forward(next.clone()) + matrix(&noise, 16, 2, &plain))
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
    fn fused_and_burn_learners_agree_over_300_updates() {
        const TOL: f64 = 2e-4;
        let mk = |learner| agent_with(Td3Config { learner, ..Default::default() });
        let (mut fused, mut burn) = (mk(Learner::Fused), mk(Learner::Burn));
        assert!(matches!((&fused.actor, &fused.critic), (Policy::Fused(_), Critic::Fused(_))));
        assert!(matches!((&burn.actor, &burn.critic), (Policy::Burn { .. }, Critic::Burn { .. })));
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

    /// A checkpoint keeps its learner's Adam state; the other learner refuses it by name instead
    /// of silently restarting Adam.
    #[test]
    fn checkpoints_of_the_other_learner_are_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("dgn-td3-learner-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut nets = NetsConfig::cpu(4, 2);
        nets.actor.hidden = 16;
        nets.critic.hidden = 16;
        let burn = agent_with(Td3Config { learner: Learner::Burn, ..Default::default() });
        burn.save_nets(&dir).unwrap();
        let mut fused = agent();
        let err = fused.load_nets_state(&dir, &nets).unwrap_err();
        assert!(
            err.contains("actor_adam.bin is missing")
                && err.contains("learner = \"burn\" under [td3]"),
            "{err}"
        );
        let mut back = agent_with(Td3Config { learner: Learner::Burn, ..Default::default() });
        back.load_nets_state(&dir, &nets).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        std::fs::create_dir_all(&dir).unwrap();
        fused.save_nets(&dir).unwrap();
        let err = back.load_nets_state(&dir, &nets).unwrap_err();
        assert!(
            err.contains("actor_optim.bpk is missing")
                && err.contains("learner = \"fused\" under [td3]"),
            "{err}"
        );
        let mut again = agent();
        again.load_nets_state(&dir, &nets).unwrap();
        let values = |ag: &Td3Agent| {
            let obs = matrix(&batch(8).obs, 8, 4, &Device::flex());
            let x = Tensor::cat(vec![obs.clone(), Tensor::zeros([8, 2], &Device::flex())], 1);
            (host(ag.actor_target().forward(obs)), host(ag.critic_target().forward_input(x)))
        };
        assert_eq!(values(&again), values(&fused));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
