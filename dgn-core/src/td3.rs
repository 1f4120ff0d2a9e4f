//! The RL base of DGN: TD3 with a REDQ-style critic ensemble and RLPD's 50/50 demo batches, as
//! the official code runs it (`QAgent`, `rl/q_agent.py`). DGN changes only the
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
//!
//! Longer than 600 lines on purpose: its ~350 lines of tests compare the fused and burn learners
//! update by update, and belong beside the two paths they check.

use std::path::Path;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::fused::actor::FusedActor;
use crate::fused::adam::AdamHyper;
use crate::fused::{FusedCritic, Params};
// Re-exported where they lived before issue 25 moved them out (for `advanced::td3`).
pub use crate::learner::Learner;
pub use crate::nets::choose_subset;
use crate::nets::{dropout_mask_values, dropout_masks, Actor, CriticEnsemble, NetsConfig};
use crate::replay::{Batch, EpisodeReplay};
use crate::rng::fill_normal;
use crate::tensors::{concat_rows, host, matrix, min_rows, scalar};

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
    /// How the critic and the actor are trained: `"fused"` (fast) or `"burn"` (the reference).
    pub learner: Learner,
    /// An actor with dropout keeps it in the target actor's bootstrap forward: the official
    /// target is a deep copy never put in eval mode (`q_agent.py:84-85, :423`). Only matters
    /// with `actor_dropout > 0` (IBRL, DGN's Fig. 4 variant).
    pub target_actor_dropout: bool,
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
            target_actor_dropout: true,
        }
    }
}

/// Means over the updates of one `rl_train` call.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UpdateStats {
    /// Mean critic loss.
    pub critic_loss: f64,
    /// Mean actor loss.
    pub actor_loss: f64,
    /// Mean online `Q(s, a)` over members and batch.
    pub q_mean: f64,
}

/// How the TD target picks the next action (`bootstrap_method`, `q_agent.py:442-449`).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per agent
pub enum Bootstrap {
    /// `a' = clamp(μ̄(s') + clip(ε))`: TD3, RLPD, DGN and RFT.
    Rl,
    /// IBRL: a soft choice between that and the frozen BC policy's `π_BC(s')` (`src/ibrl.rs`).
    Ibrl(crate::ibrl::IbrlChoice),
}

/// RFT's behaviour-cloning term in the actor loss: `coef · mean_B ‖clamp(μ(s)) − a‖²` on its own
/// demo batch (`q_agent.py:542-592`).
#[derive(Debug, Clone, Copy)]
pub struct BcTerm<'a> {
    /// Demo states.
    pub obs: &'a [f32],
    /// Demo actions.
    pub actions: &'a [f32],
    /// Rows.
    pub rows: usize,
    /// `bc_loss_coef · ratio`.
    pub coef: f64,
}

/// The critic ensemble, its target and its optimiser, on one of the two [`Learner`]s.
#[allow(clippy::large_enum_variant)] // one per agent; the fused state is boxed for its buffers
pub enum Critic {
    /// Online module on the autodiff device, target on its plain inner device.
    Burn {
        /// Online ensemble.
        online: CriticEnsemble,
        /// Target ensemble.
        target: CriticEnsemble,
        /// Its optimiser.
        opt: ModuleOptimizer,
    },
    /// The fused learner.
    Fused(Box<FusedCritic>),
}

/// The actor, its target and its optimiser, on one of the two [`Learner`]s.
#[allow(clippy::large_enum_variant)]
pub enum Policy {
    /// Online module on the autodiff device, target on its plain inner device.
    Burn {
        /// Online actor.
        online: Actor,
        /// Target actor.
        target: Actor,
        /// Its optimiser.
        opt: ModuleOptimizer,
    },
    /// The fused learner.
    Fused(Box<FusedActor>),
}

/// Every net of a TD3 agent. A checkpoint stores them as one record; the Adam states go beside
/// it (burn records, or the fused learner's own files).
#[derive(Module, Debug)]
pub struct Td3Nets {
    /// Online actor.
    pub actor: Actor,
    /// Target actor.
    pub actor_target: Actor,
    /// Online critics.
    pub critic: CriticEnsemble,
    /// Target critics.
    pub critic_target: CriticEnsemble,
}

impl Td3Nets {
    /// The structure `nets` describes, online nets on the autodiff `device` and targets on its
    /// plain inner device, to load a record into.
    pub fn template(nets: &NetsConfig, device: &Device) -> Self {
        let plain = device.clone().inner();
        Self {
            actor: nets.actor.init(device),
            actor_target: nets.actor.init(&plain),
            critic: nets.critic.init(device),
            critic_target: nets.critic.init(&plain),
        }
    }
}

/// Where a net's Adam state lives in a checkpoint, by learner (TD3's nets and IQL's ensembles).
pub(crate) struct AdamFiles {
    pub burn_optim: &'static str,
    pub fused_adam: &'static str,
}

const CRITIC_ADAM: AdamFiles =
    AdamFiles { burn_optim: "critic_optim.bpk", fused_adam: "critic_adam.bin" };
const ACTOR_ADAM: AdamFiles =
    AdamFiles { burn_optim: "actor_optim.bpk", fused_adam: "actor_adam.bin" };

impl AdamFiles {
    /// Refuses a checkpoint written by the other learner, naming the setting (`learner` under
    /// `[section]`) that reads it.
    pub(crate) fn check(&self, dir: &Path, fused: bool, section: &str) -> Result<(), String> {
        let (want, other, name) = if fused {
            (self.fused_adam, self.burn_optim, "burn")
        } else {
            (self.burn_optim, self.fused_adam, "fused")
        };
        if !dir.join(want).exists() && dir.join(other).exists() {
            return Err(format!(
                "{want} is missing: this checkpoint was trained with {section}.learner = \
                 \"{name}\" (its Adam state is {other}); to resume it, set learner = \"{name}\" \
                 under [{section}] in the run's config.toml"
            ));
        }
        Ok(())
    }
}

/// Replaces `opt` by the optimiser state in `dir/file` (a burn record), the error naming `file`.
pub fn reload_optimizer(opt: &mut ModuleOptimizer, dir: &Path, file: &str) -> Result<(), String> {
    crate::device::load_optimizers_on_host();
    let old = std::mem::replace(opt, AdamConfig::new().init());
    *opt = old.load(dir.join(file)).map_err(|e| format!("{file}: {e}"))?;
    Ok(())
}

fn record_err(file: &'static str) -> impl Fn(burn::store::RecordError) -> String {
    move |e| format!("{file}: {e}")
}

/// The TD3/RLPD learner: online nets on an autodiff device, targets on its plain inner device.
pub struct Td3Agent {
    /// The settings.
    pub cfg: Td3Config,
    /// The actor and its learner.
    pub actor: Policy,
    /// The critics and their learner.
    pub critic: Critic,
    /// How targets bootstrap.
    pub bootstrap: Bootstrap,
    /// Host copy of the online actor for rollouts and DGN's deltas, refreshed after every actor
    /// step: on a GPU learner, a batch-1 forward on the CPU costs less than a device round trip.
    actor_eval: Actor,
    device: Device,
    plain: Device,
    /// [`crate::device::host_device`], where `actor_eval` lives.
    host: Device,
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
        let host = crate::device::host_device();
        let fused = cfg.learner == Learner::Fused;
        let critic = if fused {
            let f = FusedCritic::from_modules(&critic, &critic, hyper)
                .expect("CriticEnsembleConfig builds a structure the fused learner supports");
            Critic::Fused(Box::new(f))
        } else {
            Critic::Burn { target: critic.valid(), online: critic, opt: adam.init() }
        };
        let actor_eval = to_host(actor.valid(), &plain, &host);
        // An actor the fused learner does not cover stays on burn.
        let actor = match fused.then(|| FusedActor::from_modules(&actor, &actor, hyper)) {
            Some(Ok(f)) => Policy::Fused(Box::new(f)),
            _ => Policy::Burn { target: actor.valid(), online: actor, opt: adam.init() },
        };
        Self {
            actor,
            critic,
            bootstrap: Bootstrap::Rl,
            actor_eval,
            cfg,
            device: device.clone(),
            plain,
            host,
            obs_dim,
            action_dim,
        }
    }

    /// This agent with its learner on `device` (autodiff or not), before any update: the nets
    /// travel as a device-independent record (as a checkpoint would), the optimisers start
    /// afresh. A fresh agent is built on the host, where the run's seeded RNG initialises it,
    /// and then moved, so a run starts from the same nets on every device. The fused learner
    /// is CPU code: moving it off the CPU is an error that names `td3.learner`.
    pub fn moved(self, nets: &NetsConfig, device: &Device) -> Result<Self, String> {
        let device = if device.is_autodiff() { device.clone() } else { device.clone().autodiff() };
        if device == self.device {
            return Ok(self);
        }
        let on_cpu = device.clone().inner() == self.host;
        if !on_cpu && (self.cfg.learner == Learner::Fused) {
            return Err(
                "td3.learner = \"fused\" runs on the CPU only; set td3.learner = \"burn\" to \
                 train on a GPU"
                    .into(),
            );
        }
        self.rebuilt_on(nets, &device)
    }

    /// [`moved`](Self::moved)'s copy: the nets through a record onto templates on the autodiff
    /// `device`, fresh optimisers. (On one device too, for the tests.)
    fn rebuilt_on(self, nets: &NetsConfig, device: &Device) -> Result<Self, String> {
        let record = self.nets().into_record();
        let n = Td3Nets::template(nets, device)
            .try_load_record(record)
            .map_err(|e| format!("moving the TD3 nets to the learner's device: {e}"))?;
        let mut moved = Self::from_parts(self.cfg, n.actor, n.critic, device);
        match &mut moved.actor {
            Policy::Burn { target, .. } => *target = n.actor_target,
            Policy::Fused(f) => f.set_target(&n.actor_target)?,
        }
        match &mut moved.critic {
            Critic::Burn { target, .. } => *target = n.critic_target,
            Critic::Fused(f) => f.set_target(&n.critic_target)?,
        }
        moved.bootstrap = self.bootstrap;
        Ok(moved)
    }

    /// The autodiff device of the online nets.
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
        host(self.actor_eval.forward(matrix(obs, rows, self.obs_dim, &self.host)))
    }

    /// Rebuilds the host actor copy from the online actor (after a step or a checkpoint load).
    pub fn refresh_eval(&mut self) {
        self.actor_eval = to_host(self.actor_online(), &self.plain, &self.host);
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

    /// [`critic_target`](Self::critic_target) on the host, for IBRL's evaluation threads.
    pub fn critic_target_host(&self) -> CriticEnsemble {
        to_host(self.critic_target(), &self.plain, &self.host)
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
    ///
    /// Draws, in order: the smoothing noise; the target actor's dropout masks (if any); for
    /// IBRL the scoring pair and the choices; then `K`.
    pub fn td_target(&mut self, b: &Batch, rng: &mut impl Rng) -> Vec<f32> {
        let n = b.size;
        let noise = self.smoothing_noise(rng, n);
        let mu_next = self.target_mu(&b.next_obs, n, rng);
        let lim = ACTION_LIMIT as f32;
        let a_rl: Vec<f32> =
            mu_next.iter().zip(&noise).map(|(m, z)| (m + z).clamp(-lim, lim)).collect();
        let a_next = match self.bootstrap.clone() {
            Bootstrap::Rl => a_rl,
            Bootstrap::Ibrl(choice) => {
                // IBRL's frozen BC policy lives on the host, with its rollouts.
                let a_bc = choice.bc_actions(&b.next_obs, n, &self.host);
                let pair = choose_subset(rng, self.critic.members(), self.cfg.target_subset);
                let q_rl = self.min_q(Params::Target, &pair, &b.next_obs, &a_rl, n);
                let q_bc = self.min_q(Params::Target, &pair, &b.next_obs, &a_bc, n);
                let use_bc = choice.choose(&q_rl, &q_bc, rng);
                crate::ibrl::pick_rows(&a_rl, &a_bc, &use_bc, self.action_dim)
            }
        };
        let subset = choose_subset(rng, self.critic.members(), self.cfg.target_subset);
        let q_min = self.min_q(Params::Target, &subset, &b.next_obs, &a_next, n);
        (0..n).map(|i| b.rewards[i] + b.bootstrap[i] * q_min[i]).collect()
    }

    /// `μ̄(s')` of the target actor, with fresh dropout masks when the actor has dropout and
    /// `target_actor_dropout` is on.
    fn target_mu(&mut self, obs: &[f32], n: usize, rng: &mut impl Rng) -> Vec<f32> {
        match &mut self.actor {
            Policy::Burn { target, .. } => {
                let x = matrix(obs, n, self.obs_dim, &self.plain);
                let p = target.dropout_prob();
                if p > 0.0 && self.cfg.target_actor_dropout {
                    let (w, l) = (target.hidden_width(), target.hidden.len());
                    let masks = dropout_masks(rng, p, n, w, l, &self.plain);
                    host(target.forward_with_masks(x, &masks))
                } else {
                    host(target.forward(x))
                }
            }
            Policy::Fused(f) => {
                let p = f.dropout();
                if p > 0.0 && self.cfg.target_actor_dropout {
                    let (w, l) = (self.actor_eval.hidden_width(), self.actor_eval.hidden.len());
                    let masks = dropout_mask_values(rng, p, n, w, l);
                    f.forward_masked(Params::Target, obs, n, Some(&masks))
                } else {
                    f.forward(Params::Target, obs, n)
                }
            }
        }
    }

    /// `min_{j ∈ members} Qⱼ(s, a)` per row, of the online or the target critic.
    pub fn min_q(
        &mut self,
        which: Params,
        members: &[i64],
        obs: &[f32],
        actions: &[f32],
        n: usize,
    ) -> Vec<f32> {
        let q = match &mut self.critic {
            Critic::Burn { online, target, .. } => {
                let net = match which {
                    Params::Online => online.valid(),
                    Params::Target => target.clone(),
                };
                let k = members.len();
                let idx = Tensor::<1, Int>::from_data(
                    TensorData::new(members.to_vec(), [k]),
                    &self.plain,
                );
                let s = matrix(obs, n, self.obs_dim, &self.plain);
                let a = matrix(actions, n, self.action_dim, &self.plain);
                host(net.select_members(idx).forward(s, a))
            }
            Critic::Fused(f) => {
                let x = concat_rows(obs, self.obs_dim, actions, self.action_dim);
                let members: Vec<usize> = members.iter().map(|&k| k as usize).collect();
                f.q_values(which, &members, &x, n)
            }
        }; // [K, n]
        min_rows(&q, n)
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
        self.update_actor_with(b, rng, None)
    }

    /// [`update_actor`](Self::update_actor) plus RFT's BC term on its own batch, when given.
    /// Draws the smoothing noise, then the online actor's dropout masks (if any).
    pub fn update_actor_with(&mut self, b: &Batch, rng: &mut impl Rng, bc: Option<BcTerm>) -> f64 {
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
                // One forward over [b.obs; bc.obs]: rows are independent, so the first n are the
                // RL batch's μ.
                let mut obs = b.obs.clone();
                if let Some(t) = &bc {
                    obs.extend_from_slice(t.obs);
                }
                let rows = n + bc.map_or(0, |t| t.rows);
                // The RL batch's masks, then the BC batch's: the burn path's draws.
                let p = f.dropout();
                let (w, l) = (self.actor_eval.hidden_width(), self.actor_eval.hidden.len());
                let masks = (p > 0.0).then(|| {
                    let mut m = dropout_mask_values(rng, p, n, w, l);
                    if let Some(t) = &bc {
                        let extra = dropout_mask_values(rng, p, t.rows, w, l);
                        m.iter_mut().zip(extra).for_each(|(a, e)| a.extend(e));
                    }
                    m
                });
                let mu = f.forward_masked(Params::Online, &obs, rows, masks.as_deref());
                let split = n * self.action_dim;
                let a: Vec<f32> = mu[..split].iter().zip(&noise).map(|(m, z)| m + z).collect();
                let (mut loss, mut da) = critic_grad(&mut self.critic, &a);
                if let Some(t) = bc {
                    let (bc_loss, d_bc) = bc_mse_grad(&mu[split..], t.actions, t.rows);
                    loss += t.coef * bc_loss;
                    da.extend(d_bc.iter().map(|g| g * t.coef as f32));
                }
                f.step(&obs, &da, lr, tau);
                loss
            }
            Policy::Burn { online, target, opt } => {
                let obs = matrix(&b.obs, n, self.obs_dim, &self.device);
                let masks = |rows: usize, rng: &mut _| {
                    let p = online.dropout_prob();
                    (p > 0.0).then(|| {
                        let (w, l) = (online.hidden_width(), online.hidden.len());
                        dropout_masks(rng, p, rows, w, l, &self.device)
                    })
                };
                let forward = |net: &Actor, x: Tensor<2>, m: Option<Vec<Tensor<2>>>| match m {
                    Some(m) => net.forward_with_masks(x, &m),
                    None => net.forward(x),
                };
                let m = masks(n, rng);
                let a = forward(online, obs.clone(), m)
                    + matrix(&noise, n, self.action_dim, &self.device);
                let bc_loss = bc.map(|t| {
                    let m = masks(t.rows, rng);
                    let mu = forward(online, matrix(t.obs, t.rows, self.obs_dim, &self.device), m);
                    let act = matrix(t.actions, t.rows, self.action_dim, &self.device);
                    let mse = (mu.clamp(-ACTION_LIMIT, ACTION_LIMIT) - act).square().sum();
                    mse.div_scalar(t.rows as f64).mul_scalar(t.coef)
                });
                let (loss, grads) = match &mut self.critic {
                    Critic::Burn { online: q, .. } => {
                        // Straight-through clamp: the forward value is clamped, the gradient
                        // passes unchanged.
                        let a =
                            a.clone() + (a.clone().clamp(-ACTION_LIMIT, ACTION_LIMIT) - a).detach();
                        let mut loss = -q.valid().forward(obs, a).min_dim(0).mean();
                        if let Some(bc) = bc_loss {
                            loss = loss + bc;
                        }
                        (scalar(loss.clone().detach()), loss.backward())
                    }
                    critic => {
                        // `Σ a·∂L/∂a` carries the critic's gradient into the actor.
                        let (mut loss, da) = critic_grad(critic, &host(a.clone()));
                        let da = matrix(&da, n, self.action_dim, &self.device);
                        let mut surrogate = (a * da).sum();
                        if let Some(bc) = bc_loss {
                            loss += scalar(bc.clone().detach());
                            surrogate = surrogate + bc;
                        }
                        (loss, surrogate.backward())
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

    /// One behaviour-cloning step of the actor alone, `mean_B ‖clamp(μ(s)) − a‖²`
    /// (`q_agent.py:509-529, 643-657`), leaving the target actor where it is: RFT's pretraining.
    /// Returns the loss. Without dropout (RFT's actor has none; the fused learner would skip
    /// it, burn's would draw from the device RNG).
    pub fn pretrain_actor_step(&mut self, obs: &[f32], actions: &[f32], rows: usize) -> f64 {
        let lr = self.cfg.actor_lr;
        let loss = match &mut self.actor {
            Policy::Fused(f) => {
                let mu = f.forward(Params::Online, obs, rows);
                let (loss, d_mu) = bc_mse_grad(&mu, actions, rows);
                f.step_untargeted(obs, &d_mu, lr, None);
                loss
            }
            Policy::Burn { online, target, opt } => {
                let mu = online.forward(matrix(obs, rows, self.obs_dim, &self.device));
                let act = matrix(actions, rows, self.action_dim, &self.device);
                let loss = (mu.clamp(-ACTION_LIMIT, ACTION_LIMIT) - act)
                    .square()
                    .sum()
                    .div_scalar(rows as f64);
                let value = scalar(loss.clone().detach());
                let grads = GradientsParams::from_grads(loss.backward(), &*online);
                let placeholder = target.clone();
                *online = opt.step(lr, std::mem::replace(online, placeholder), grads);
                value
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
        let mut stats = self.critic_updates(replay, demos, rng, batch);
        stats.actor_loss = self.update_actor(batch, rng);
        stats
    }

    /// The critic half of [`rl_train`](Self::rl_train); `batch` is left holding the last batch,
    /// on which the actor step follows.
    pub fn critic_updates(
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
        stats
    }

    /// Plain-device copies of every net, for a checkpoint record.
    pub fn nets(&self) -> Td3Nets {
        Td3Nets {
            actor: self.actor_online(),
            actor_target: self.actor_target(),
            critic: self.critic_online(),
            critic_target: self.critic_target(),
        }
    }

    /// Writes the Adam states of the actor and the critic into checkpoint directory `dir`.
    pub fn save_optimizers(&self, dir: &Path) -> Result<(), String> {
        let (a, c) = (&ACTOR_ADAM, &CRITIC_ADAM);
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

    /// The agent of checkpoint `dir`: its nets (`nets`, as [`nets`](Self::nets) gave them) and
    /// the Adam states [`save_optimizers`](Self::save_optimizers) wrote. A checkpoint of the
    /// other [`Learner`] is refused with the setting that reads it.
    pub fn restore(
        cfg: Td3Config,
        nets: Td3Nets,
        dir: &Path,
        device: &Device,
    ) -> Result<Self, String> {
        let (a, c) = (&ACTOR_ADAM, &CRITIC_ADAM);
        let mut agent = Self::from_parts(cfg, nets.actor, nets.critic, device);
        let reload = |opt: &mut ModuleOptimizer, f: &str| reload_optimizer(opt, dir, f);
        match &mut agent.actor {
            Policy::Burn { target, opt, .. } => {
                a.check(dir, false, "td3")?;
                *target = nets.actor_target;
                reload(opt, a.burn_optim)?;
            }
            Policy::Fused(f) => {
                a.check(dir, true, "td3")?;
                f.set_target(&nets.actor_target)?;
                f.load_adam(&dir.join(a.fused_adam))?;
            }
        }
        match &mut agent.critic {
            Critic::Burn { target, opt, .. } => {
                c.check(dir, false, "td3")?;
                *target = nets.critic_target;
                reload(opt, c.burn_optim)?;
            }
            Critic::Fused(f) => {
                c.check(dir, true, "td3")?;
                f.set_target(&nets.critic_target)?;
                f.load_adam(&dir.join(c.fused_adam))?;
            }
        }
        agent.refresh_eval();
        Ok(agent)
    }
}

/// `m` (on `plain`) on `host`: itself when they are one device.
pub(crate) fn to_host<M: Module>(m: M, plain: &Device, host: &Device) -> M {
    if plain == host {
        m
    } else {
        m.to_device(host)
    }
}

/// `(mean_B ‖clamp(μ) − a‖², its gradient in μ)`. Here the clamp passes no gradient where it
/// binds; the official code's clamp is straight-through (`ibrl_utils.py:107-110`: the clamped
/// value, the unclamped gradient). They differ only where |μ| ≥ 1 − 1e-6; μ is a tanh output,
/// so there the straight-through gradient reaches the weights scaled by `1 − μ² ≤ 2e-6`, and
/// by exactly 0 where f32 rounds tanh to ±1.
pub fn bc_mse_grad(mu: &[f32], actions: &[f32], rows: usize) -> (f64, Vec<f32>) {
    let lim = ACTION_LIMIT as f32;
    let scale = 2.0 / rows as f32;
    let mut loss = 0f64;
    let grad = mu
        .iter()
        .zip(actions)
        .map(|(&m, &a)| {
            let c = m.clamp(-lim, lim);
            loss += ((c - a) as f64).powi(2);
            if m.abs() < lim {
                scale * (c - a)
            } else {
                0.0
            }
        })
        .collect();
    (loss / rows as f64, grad)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream_rng, Stream};
    use burn::store::ModuleRecord;
    use rand::RngExt;

    fn agent() -> Td3Agent {
        agent_with(Td3Config::default())
    }

    /// What a learner on another device starts from: [`Td3Agent::moved`]'s record copy keeps
    /// every net (online and target, actor and critic) and the bootstrap, on both learners.
    /// Only the CPU exists here, so the copy is made onto a fresh CPU device value; the GPU
    /// takes the same path with `Compute::Cuda(N).device()`.
    #[test]
    fn a_moved_agent_keeps_its_nets() {
        for learner in [Learner::Burn, Learner::Fused] {
            let mut a = agent_with(Td3Config { learner, ..Td3Config::default() });
            let mut rng = stream_rng(1, Stream::Update, 0);
            for k in 0..3 {
                let b = batch(16 + k);
                a.update_critic(&b, &mut rng);
                a.update_actor(&b, &mut rng);
            }
            let mut nets = NetsConfig::cpu(4, 2);
            nets.actor.hidden = 16;
            nets.critic.hidden = 16;
            let b = batch(8);
            let probe = |a: &mut Td3Agent| {
                let mu = a.act_mean(&b.obs, 8);
                let q = a.min_q(Params::Target, &[0, 3], &b.obs, &b.actions, 8);
                let q_online = a.min_q(Params::Online, &[1, 4], &b.obs, &b.actions, 8);
                (mu, a.actor_target().num_params(), q, q_online)
            };
            let before = probe(&mut a);
            let device = crate::Compute::Cpu.device().unwrap().autodiff();
            let mut moved = a.rebuilt_on(&nets, &device).unwrap();
            assert_eq!(probe(&mut moved), before, "{learner:?}");
            assert_eq!(moved.device(), &device);
            let same = moved.moved(&nets, &device).unwrap();
            assert_eq!(same.device(), &device, "the same device is a no-op");
        }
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

    /// IBRL's bootstrap replayed by hand from the same draws: smoothing noise, the scoring pair,
    /// one uniform per row for the soft choice, then a *second* pair for the value (`rl/q_agent.py:442-449`).
    #[test]
    fn ibrl_bootstrap_chooses_with_one_pair_and_values_with_another() {
        let mut ag = agent();
        let plain = Device::flex();
        let bc = crate::rng::with_burn_rng(&plain, 4, || {
            crate::nets::ActorConfig::new(4, 2).with_hidden(16).init(&plain)
        });
        let choice = crate::ibrl::IbrlChoice { bc, beta: 10.0, greedy: false };
        ag.bootstrap = Bootstrap::Ibrl(choice.clone());
        let (n, b) = (64, batch(64));
        let y = ag.td_target(&b, &mut stream_rng(6, Stream::Update, 0));
        let mut r = stream_rng(6, Stream::Update, 0);
        let noise = ag.smoothing_noise(&mut r, n);
        let next = matrix(&b.next_obs, n, 4, &plain);
        let a_rl = host(
            (ag.actor_target().forward(next.clone()) + matrix(&noise, n, 2, &plain))
                .clamp(-ACTION_LIMIT, ACTION_LIMIT),
        );
        let a_bc = host(choice.bc.forward(next.clone()));
        let q = |a: &[f32]| host(ag.critic_target().forward(next.clone(), matrix(a, n, 2, &plain)));
        let (q_rl, q_bc) = (q(&a_rl), q(&a_bc)); // [5, n]
        let pmin =
            |q: &[f32], p: &[i64], i: usize| q[p[0] as usize * n + i].min(q[p[1] as usize * n + i]);
        let pair = choose_subset(&mut r, 5, 2);
        let use_bc: Vec<bool> = (0..n)
            .map(|i| r.random::<f64>() < choice.p_bc(pmin(&q_rl, &pair, i), pmin(&q_bc, &pair, i)))
            .collect();
        let value_pair = choose_subset(&mut r, 5, 2);
        assert!(use_bc.iter().any(|u| *u) && use_bc.iter().any(|u| !*u), "{use_bc:?}");
        let mut pair_matters = false;
        for i in 0..n {
            let qc = if use_bc[i] { &q_bc } else { &q_rl };
            let want = b.rewards[i] + b.bootstrap[i] * pmin(qc, &value_pair, i);
            assert!((y[i] - want).abs() < 1e-5, "row {i}: {} vs {want}", y[i]);
            let with_first = b.rewards[i] + b.bootstrap[i] * pmin(qc, &pair, i);
            pair_matters |= value_pair != pair && (with_first - want).abs() > 1e-6;
        }
        assert!(pair_matters || value_pair == pair, "the value must come from the second pair");
    }

    /// With actor dropout (IBRL's 0.5) the target actor keeps dropout in the bootstrap, with
    /// masks drawn right after the smoothing noise, on both learners; `target_actor_dropout =
    /// false` turns it off.
    #[test]
    fn target_actor_keeps_dropout_in_the_bootstrap() {
        for learner in [Learner::Fused, Learner::Burn] {
            let dev = Device::flex().autodiff();
            let mut nets = NetsConfig::cpu(4, 2);
            nets.actor.hidden = 16;
            nets.critic.hidden = 16;
            nets.actor.dropout = 0.5;
            let mk = |on| {
                let cfg = Td3Config { target_actor_dropout: on, learner, ..Default::default() };
                crate::rng::with_burn_rng(&dev, 9, || Td3Agent::new(cfg, &nets, &dev))
            };
            let (mut on, mut off) = (mk(true), mk(false));
            let fused = matches!(on.actor, Policy::Fused(_));
            assert_eq!(fused, learner == Learner::Fused, "a dropout actor trains on either");
            let (n, b) = (32, batch(32));
            let plain = Device::flex();
            let y_on = on.td_target(&b, &mut stream_rng(1, Stream::Update, 0));
            let y_off = off.td_target(&b, &mut stream_rng(1, Stream::Update, 0));
            let mut r = stream_rng(1, Stream::Update, 0);
            let noise = on.smoothing_noise(&mut r, n);
            let masks = dropout_masks(&mut r, 0.5, n, 16, 3, &plain);
            let subset = choose_subset(&mut r, 5, 2);
            let next = matrix(&b.next_obs, n, 4, &plain);
            let mu = on.actor_target().forward_with_masks(next.clone(), &masks);
            let a = (mu + matrix(&noise, n, 2, &plain)).clamp(-ACTION_LIMIT, ACTION_LIMIT);
            let q = host(on.critic_target().forward(next, a));
            for i in 0..n {
                let q_pair = q[subset[0] as usize * n + i].min(q[subset[1] as usize * n + i]);
                let want = b.rewards[i] + b.bootstrap[i] * q_pair;
                assert!(
                    (y_on[i] - want).abs() < 1e-5,
                    "{learner:?} row {i}: {} vs {want}",
                    y_on[i]
                );
            }
            assert_ne!(y_on, y_off);
        }
    }

    /// IBRL's dropout actor trains alike on both learners: identical masks from the same
    /// stream, 100 critic steps with an actor step after every fifth, losses within 2e-4.
    #[test]
    fn fused_and_burn_dropout_actors_agree() {
        const TOL: f64 = 2e-4;
        let dev = Device::flex().autodiff();
        let mut nets = NetsConfig::cpu(4, 2);
        nets.actor.hidden = 16;
        nets.critic.hidden = 16;
        nets.actor.dropout = 0.5;
        let mk = |learner| {
            let cfg = Td3Config { learner, ..Default::default() };
            crate::rng::with_burn_rng(&dev, 9, || Td3Agent::new(cfg, &nets, &dev))
        };
        let (mut fused, mut burn) = (mk(Learner::Fused), mk(Learner::Burn));
        let batches: Vec<Batch> = (0..4).map(|k| batch_k(64, k)).collect();
        let (mut rf, mut rb) = (stream_rng(3, Stream::Update, 0), stream_rng(3, Stream::Update, 0));
        let mut worst = 0f64;
        for i in 0..100 {
            let b = &batches[i % 4];
            let (lf, _) = fused.update_critic(b, &mut rf);
            let (lb, _) = burn.update_critic(b, &mut rb);
            worst = worst.max((lf - lb).abs() / lb.abs());
            if i % 5 == 4 {
                let (af, ab) = (fused.update_actor(b, &mut rf), burn.update_actor(b, &mut rb));
                worst = worst.max((af - ab).abs() / ab.abs().max(1e-3));
            }
        }
        assert!(worst <= TOL, "worst relative difference {worst:.2e}");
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
        let dev = Device::flex().autodiff();
        let burn_cfg = Td3Config { learner: Learner::Burn, ..Default::default() };
        let save = |ag: &Td3Agent| {
            ag.nets().save_file(dir.join("nets.bpk")).unwrap();
            ag.save_optimizers(&dir).unwrap();
        };
        let mut nets_cfg = NetsConfig::cpu(4, 2);
        nets_cfg.actor.hidden = 16;
        nets_cfg.critic.hidden = 16;
        let load = |cfg: Td3Config| {
            let record = ModuleRecord::load(dir.join("nets.bpk")).unwrap();
            let nets = Td3Nets::template(&nets_cfg, &dev).try_load_record(record).unwrap();
            Td3Agent::restore(cfg, nets, &dir, &dev)
        };
        save(&agent_with(burn_cfg.clone()));
        let err = load(Td3Config::default()).err().unwrap();
        assert!(
            err.contains("actor_adam.bin is missing")
                && err.contains("learner = \"burn\" under [td3]"),
            "{err}"
        );
        load(burn_cfg.clone()).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        std::fs::create_dir_all(&dir).unwrap();
        let fused = agent();
        save(&fused);
        let err = load(burn_cfg).err().unwrap();
        assert!(
            err.contains("actor_optim.bpk is missing")
                && err.contains("learner = \"fused\" under [td3]"),
            "{err}"
        );
        let again = load(Td3Config::default()).unwrap();
        let values = |ag: &Td3Agent| {
            let obs = matrix(&batch(8).obs, 8, 4, &Device::flex());
            let x = Tensor::cat(vec![obs.clone(), Tensor::zeros([8, 2], &Device::flex())], 1);
            (host(ag.actor_target().forward(obs)), host(ag.critic_target().forward_input(x)))
        };
        assert_eq!(values(&again), values(&fused));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
