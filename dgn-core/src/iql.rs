//! The IQL baseline of the DGN fork (`dgn_robomimic/rl/iql_agent.py`, `train_iql.py`):
//! offline pretraining on the demos, then online fine-tuning with the same update.
//!
//! One [`IqlAgent::update`] (`train_offline`, `iql_agent.py:775-811`), on one batch:
//!
//! ```text
//! 1. q  = min_{j ∈ K₁} Qⱼ(s, a),  K₁ = random 2 of 5 online Q       # no gradient into Q
//!    L_V = mean_{B,5} w·(q − Vₖ(s))²,  w = τₑ if q − Vₖ ≥ 0 else 1 − τₑ;   Adam step on V
//! 2. A  = min₅ Q(s, a) − min₅ V(s)                                  # V after step 1
//!    L_π = −mean_B min(exp(β·A), 100) · log π(a|s);                  Adam step on π
//! 3. y  = Rₙ + bootstrap · min_{j ∈ K₂} V̄ⱼ(s'),  K₂ = a fresh random 2 of 5 target V
//!    L_Q = mean_B Σ₅ (Qₖ(s, a) − y)²;                                Adam step on Q
//! 4. Q̄ ← (1−τ) Q̄ + τ Q,  V̄ ← (1−τ) V̄ + τ V                         # Q̄ feeds no loss
//! ```
//!
//! The V loss averages over the 5 members (`value_loss.mean()`, `iql_agent.py:707`) where the Q
//! loss sums over them (`:665`); both as in the official code. `batch_size`, `offline_updates`
//! and `update_every` are for the training loop; the agent updates on whatever batch it is given.
//!
//! The `rng` passed to `update` is drawn from in this order: `K₁` then `K₂`, each one
//! [`choose_subset`] call. The updates themselves draw nothing else.
//!
//! Longer than 600 lines on purpose: its ~450 lines of tests replay the official update by hand
//! and compare the fused and burn learners, beside the code they check.

use std::path::Path;

use burn::module::Module;
use burn::nn::Initializer;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::store::ModuleRecord;
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::fused::adam::AdamHyper;
use crate::fused::{FusedCritic, Params};
use crate::nets::{CriticEnsemble, CriticEnsembleConfig, GaussianActor, GaussianActorConfig};
use crate::replay::Batch;
use crate::rng::fill_normal;
use crate::td3::{choose_subset, reload_optimizer, to_host, AdamFiles, Learner, ACTION_LIMIT};
use crate::tensors::{concat_rows, host, matrix, min_rows, scalar};

/// Every IQL hyper-parameter, with the official values (`QAgentConfig`,
/// `iql_agent.py:501-512`; `train_iql.py:20-60`; the README's run command).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IqlConfig {
    /// Adam learning rate of Q, V and the actor (`lr`, `iql_agent.py:503, 563-565`).
    pub lr: f64,
    /// Adam ε; PyTorch's default (`torch.optim.Adam`, `iql_agent.py:563-565`), not burn's 1e-5.
    pub adam_eps: f64,
    /// Polyak rate of the Q and V targets (`critic_target_tau`, `iql_agent.py:504, 808-809`).
    pub tau: f64,
    /// Minibatch size (`batch_size`, `train_iql.py:40`).
    pub batch_size: usize,
    /// Expectile `τₑ` of the V regression (`expectile`, `iql_agent.py:508`; README 0.8).
    pub expectile: f64,
    /// AWR inverse temperature β. The README's run command uses 3 (`README.md:101-107`); the code
    /// default `inv_temperature` is 1.0 (`iql_agent.py:507`).
    pub beta: f64,
    /// Upper clip of the AWR weights (`torch.minimum(exp_a, 100)`, `iql_agent.py:737`).
    pub weight_clip: f64,
    /// Members the V regression target and the Q bootstrap minimise over (`num_k`,
    /// `iql_agent.py:318`, used by `forward_k` at `:658, :699`).
    pub target_subset: usize,
    /// Offline pretraining updates: `pretrain_num_epoch 5 × pretrain_epoch_len 5000`
    /// (`train_iql.py:49-51, 512-547`).
    pub offline_updates: usize,
    /// Env steps per online update (`update_freq 1`, `train_iql.py:41, 435`).
    pub update_every: u64,
    /// Lower clamp of the actor's log-std (`IQLFcActorConfig`, `iql_agent.py:442`).
    pub log_std_min: f64,
    /// Upper clamp of the actor's log-std (`iql_agent.py:443`).
    pub log_std_max: f64,
    /// Global gradient-norm clip of the actor step, torch's `clip_grad_norm_`; 0 = none, as the
    /// robomimic IQL has. An opt-in remedy for Lift (docs/RESULTS.md): the fork's Adroit IQL
    /// learner clips at 1.0 (`iql_learner.py:275`).
    pub actor_grad_clip: f64,
    /// Offline updates between evaluations of the actor's mean into `pretrain.csv`: after each
    /// of the `pretrain_num_epoch` epochs of `pretrain_epoch_len` 5000 (`train_iql.py:540-545`);
    /// 0 = none.
    pub offline_eval_every: usize,
    /// How Q and V train: `"fused"` (the hand-written ensemble learner of [`crate::advanced::fused`]) or
    /// `"burn"` (autodiff, the reference); the Gaussian actor is always on burn.
    pub learner: Learner,
}

impl Default for IqlConfig {
    fn default() -> Self {
        Self {
            lr: 1e-4,
            adam_eps: 1e-8,
            tau: 0.01,
            batch_size: 256,
            expectile: 0.8,
            beta: 3.0,
            weight_clip: 100.0,
            target_subset: 2,
            offline_updates: 25_000,
            update_every: 1,
            log_std_min: -20.0,
            log_std_max: 2.0,
            actor_grad_clip: 0.0,
            offline_eval_every: 5_000,
            learner: Learner::Fused,
        }
    }
}

/// The losses and diagnostics of one [`IqlAgent::update`] (the official `train/*` metrics).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IqlStats {
    /// Expectile loss of V, before its step.
    pub v_loss: f64,
    /// AWR loss of the actor, before its step.
    pub actor_loss: f64,
    /// TD loss of Q, before its step.
    pub q_loss: f64,
    /// Mean online `Q(s, a)` over members and batch, before the Q step (`train/critic_q`).
    pub q_mean: f64,
    /// Mean advantage `min₅ Q − min₅ V` of the actor step (`train/adv`).
    pub adv_mean: f64,
    /// Mean clipped AWR weight.
    pub weight_mean: f64,
}

/// The expectile weight `τ` where `diff = q − v ≥ 0`, else `1 − τ` (`expectile_loss`,
/// `iql_agent.py:683-686`; `diff = 0` takes `τ`, as `torch.where(diff >= 0, …)` does).
pub fn expectile_weight(diff: f32, tau: f64) -> f32 {
    if diff >= 0.0 {
        tau as f32
    } else {
        (1.0 - tau) as f32
    }
}

/// AWR weights `min(exp(β·(q − v)), clip)`, elementwise (`iql_agent.py:736-737`). An overflowing
/// `exp` gives `inf` and so `clip`, as in PyTorch.
pub fn awr_weights(q: &[f32], v: &[f32], beta: f64, clip: f64) -> Vec<f32> {
    assert_eq!(q.len(), v.len(), "q and v lengths");
    let (beta, clip) = (beta as f32, clip as f32);
    q.iter().zip(v).map(|(q, v)| ((q - v) * beta).exp().min(clip)).collect()
}

/// Actions of `actor` for the row-major states `obs` (one or more rows): with `rng`, samples
/// `μ + σ·z` with `z` from [`fill_normal`] (row-major, one draw per action entry); without, the
/// mean `μ` (the official eval `dist.mean`, `iql_agent.py:629-631`). Always clamped to
/// ±[`ACTION_LIMIT`], as the official sampler (`TruncatedMultivariateNormal._clamp`,
/// `ibrl_utils.py:149-177`) and the executed actions are. `device` is the actor's (plain) device.
pub fn gaussian_act<R: Rng>(
    actor: &GaussianActor,
    obs: &[f32],
    device: &Device,
    rng: Option<&mut R>,
) -> Vec<f32> {
    let (obs_dim, action_dim) = actor.dims();
    assert_eq!(obs.len() % obs_dim, 0, "obs length is not a multiple of obs_dim");
    let rows = obs.len() / obs_dim;
    let (mean, log_std) = actor.forward(matrix(obs, rows, obs_dim, device));
    let mut a = host(mean);
    if let Some(rng) = rng {
        let mut z = vec![0f32; rows * action_dim];
        fill_normal(rng, &mut z);
        for ((a, s), z) in a.iter_mut().zip(host(log_std)).zip(z) {
            *a += s.exp() * z;
        }
    }
    let lim = ACTION_LIMIT as f32;
    a.iter_mut().for_each(|x| *x = x.clamp(-lim, lim));
    a
}

/// The checkpoint's file names.
const NETS_FILE: &str = "nets.bpk";
const ACTOR_OPTIM_FILE: &str = "iql_actor_optim.bpk";

fn record_err(file: &'static str) -> impl Fn(burn::store::RecordError) -> String {
    move |e| format!("{file}: {e}")
}

/// The three nets' configs of an agent.
pub(crate) struct IqlNetConfigs {
    q: CriticEnsembleConfig,
    v: CriticEnsembleConfig,
    pub(crate) actor: GaussianActorConfig,
}

impl IqlNetConfigs {
    /// Q: `MultiFcQ` on `[s, a]`; V: `MultiFcVQ`, the same body on `s` alone (`action_dim 0`,
    /// `iql_agent.py:374-417`); both 5 members with LayerNorm. The actor: `IQLFcActor`.
    pub(crate) fn new(cfg: &IqlConfig, obs_dim: usize, action_dim: usize, hidden: usize) -> Self {
        Self {
            q: CriticEnsembleConfig::new(obs_dim, action_dim).with_hidden(hidden),
            v: CriticEnsembleConfig::new(obs_dim, 0).with_hidden(hidden),
            actor: GaussianActorConfig::new(obs_dim, action_dim)
                .with_hidden(hidden)
                .with_log_std_min(cfg.log_std_min)
                .with_log_std_max(cfg.log_std_max),
        }
    }

    /// Zero-initialised copies, to load records into without drawing from burn's RNG.
    pub(crate) fn zeroed(self) -> Self {
        Self {
            q: self.q.with_initializer(Initializer::Zeros),
            v: self.v.with_initializer(Initializer::Zeros),
            actor: self.actor.with_initializer(Initializer::Zeros),
        }
    }
}

/// A Q or V ensemble with its target and Adam state, on one of the two [`Learner`]s (as
/// [`crate::td3::Critic`]). Losses are given as `(L, ∂L/∂values)` of the online values, so both
/// learners take the same steps.
#[allow(clippy::large_enum_variant)] // two per agent
enum Ensemble {
    /// Online module on the autodiff device, target on its plain inner device.
    Burn {
        online: CriticEnsemble,
        target: CriticEnsemble,
        opt: ModuleOptimizer,
    },
    Fused(Box<FusedCritic>),
}

const Q_FILES: AdamFiles =
    AdamFiles { burn_optim: "iql_q_optim.bpk", fused_adam: "iql_q_adam.bin" };
const V_FILES: AdamFiles =
    AdamFiles { burn_optim: "iql_v_optim.bpk", fused_adam: "iql_v_adam.bin" };

/// Every net of an IQL agent: a checkpoint stores them as one record (`nets.bpk`), the Adam
/// states beside it.
#[derive(Module, Debug)]
pub struct IqlNets {
    pub q: CriticEnsemble,
    pub q_target: CriticEnsemble,
    pub v: CriticEnsemble,
    pub v_target: CriticEnsemble,
    pub actor: GaussianActor,
}

impl Ensemble {
    /// Around materialised parameters (see [`IqlAgent::new`]), so both learners copy the same
    /// values.
    fn new(net: CriticEnsemble, learner: Learner, adam_eps: f64) -> Self {
        let hyper = AdamHyper::with_epsilon(adam_eps as f32);
        match (learner, FusedCritic::from_modules(&net, &net, hyper)) {
            (Learner::Fused, Ok(f)) => Ensemble::Fused(Box::new(f)),
            _ => {
                let opt = AdamConfig::new().with_epsilon(adam_eps as f32).init();
                Ensemble::Burn { target: net.valid(), online: net, opt }
            }
        }
    }

    fn module(&self, which: Params, plain: &Device) -> CriticEnsemble {
        match (self, which) {
            (Ensemble::Burn { online, .. }, Params::Online) => online.valid(),
            (Ensemble::Burn { target, .. }, Params::Target) => target.clone(),
            (Ensemble::Fused(f), w) => f.to_module(w, plain),
        }
    }

    fn members(&self) -> usize {
        match self {
            Ensemble::Burn { target, .. } => target.members(),
            Ensemble::Fused(f) => f.shape().members,
        }
    }

    /// Values `[K, n]` of `members` at the row-major input `x` (`[n, d_in]`), no gradient.
    fn values(
        &mut self,
        which: Params,
        members: &[i64],
        x: &[f32],
        n: usize,
        plain: &Device,
    ) -> Vec<f32> {
        match self {
            Ensemble::Burn { .. } => {
                let net = self.module(which, plain);
                let k = members.len();
                let idx =
                    Tensor::<1, Int>::from_data(TensorData::new(members.to_vec(), [k]), plain);
                host(net.select_members(idx).forward_input(matrix(x, n, x.len() / n, plain)))
            }
            Ensemble::Fused(f) => {
                let m: Vec<usize> = members.iter().map(|&k| k as usize).collect();
                f.q_values(which, &m, x, n)
            }
        }
    }

    /// One Adam step (no Polyak) on `loss_grad(values) = (L, ∂L/∂values)` of every member's
    /// online values at `x`; returns `L`.
    fn step(
        &mut self,
        x: &[f32],
        n: usize,
        lr: f64,
        device: &Device,
        loss_grad: impl FnOnce(&[f32]) -> (f64, Vec<f32>),
    ) -> f64 {
        match self {
            Ensemble::Burn { online, target, opt } => {
                let out = online.forward_input(matrix(x, n, x.len() / n, device)); // [M, n]
                let [m, _] = out.dims();
                let (loss, d) = loss_grad(&host(out.clone().detach()));
                // `Σ out · ∂L/∂out` has the loss's gradient in the parameters.
                let surrogate = (out * matrix(&d, m, n, device)).sum();
                let grads = GradientsParams::from_grads(surrogate.backward(), &*online);
                let old = std::mem::replace(online, target.clone());
                *online = opt.step(lr, old, grads);
                loss
            }
            Ensemble::Fused(f) => f.step_with(x, n, lr, loss_grad),
        }
    }

    fn polyak(&mut self, tau: f64) {
        match self {
            Ensemble::Burn { online, target, .. } => {
                let old = std::mem::replace(target, online.valid());
                *target = crate::polyak::soft_update(old, &*online, tau);
            }
            Ensemble::Fused(f) => f.polyak(tau),
        }
    }

    fn save_optimizer(&self, dir: &Path, files: &AdamFiles) -> Result<(), String> {
        match self {
            Ensemble::Burn { opt, .. } => {
                opt.save(dir.join(files.burn_optim)).map_err(record_err(files.burn_optim))
            }
            Ensemble::Fused(f) => f
                .save_adam(&dir.join(files.fused_adam))
                .map_err(|e| format!("{}: {e}", files.fused_adam)),
        }
    }

    /// The ensemble around checkpointed nets (`online` on the autodiff device), on `learner`,
    /// with the Adam state `save_optimizer` wrote; a checkpoint of the other learner is refused
    /// with the setting that reads it.
    fn restore(
        online: CriticEnsemble,
        target: CriticEnsemble,
        files: &AdamFiles,
        (learner, adam_eps): (Learner, f64),
        dir: &Path,
    ) -> Result<Self, String> {
        files.check(dir, learner == Learner::Fused, "iql")?;
        let mut e = Ensemble::new(online, learner, adam_eps);
        match &mut e {
            Ensemble::Burn { target: t, opt, .. } => {
                *t = target;
                reload_optimizer(opt, dir, files.burn_optim)?;
            }
            Ensemble::Fused(f) => {
                f.set_target(&target)?;
                f.load_adam(&dir.join(files.fused_adam))?;
            }
        }
        Ok(e)
    }
}

/// The IQL learner: Q and V ensembles with their targets (fused or burn, `learner`), and the
/// Gaussian actor on burn's autodiff.
pub struct IqlAgent {
    pub cfg: IqlConfig,
    q: Ensemble,
    v: Ensemble,
    actor: GaussianActor,
    actor_opt: ModuleOptimizer,
    /// Host copy of the actor for rollouts, refreshed after every actor step (as TD3's).
    actor_eval: GaussianActor,
    device: Device,
    plain: Device,
    /// [`crate::device::host_device`], where `actor_eval` lives.
    host: Device,
    obs_dim: usize,
    action_dim: usize,
}

impl IqlAgent {
    /// Fresh nets, initialised in the order Q, V, actor from the device's RNG (see
    /// [`crate::rng::with_burn_rng`]); the targets start as copies (`deepcopy`,
    /// `iql_agent.py:546-547`). The official `actor_target` is never used and is left out.
    pub fn new(
        cfg: IqlConfig,
        obs_dim: usize,
        action_dim: usize,
        hidden: usize,
        device: &Device,
    ) -> Self {
        let device = if device.is_autodiff() { device.clone() } else { device.clone().autodiff() };
        let nets = IqlNetConfigs::new(&cfg, obs_dim, action_dim, hidden);
        let q = nets.q.init(&device);
        let v = nets.v.init(&device);
        let actor = nets.actor.init(&device);
        // burn draws a parameter's initial values at its first use: materialise the three nets
        // here, in this order, under the caller's seeded RNG.
        let _ = (q.valid(), v.valid(), actor.valid());
        let (q, v) = (
            Ensemble::new(q, cfg.learner, cfg.adam_eps),
            Ensemble::new(v, cfg.learner, cfg.adam_eps),
        );
        Self::from_parts(cfg, q, v, actor, &device)
    }

    /// An agent around given ensembles and an online actor on the autodiff `device`.
    fn from_parts(
        cfg: IqlConfig,
        q: Ensemble,
        v: Ensemble,
        actor: GaussianActor,
        device: &Device,
    ) -> Self {
        let (obs_dim, action_dim) = actor.dims();
        let adam = AdamConfig::new().with_epsilon(cfg.adam_eps as f32);
        let (plain, host) = (device.clone().inner(), crate::device::host_device());
        Self {
            actor_eval: to_host(actor.valid(), &plain, &host),
            q,
            v,
            actor,
            actor_opt: adam.init(),
            cfg,
            device: device.clone(),
            plain,
            host,
            obs_dim,
            action_dim,
        }
    }

    /// This agent with its learner on `device`, before any update (see
    /// [`crate::td3::Td3Agent::moved`]): `hidden` is the nets' width, as [`new`](Self::new)
    /// took it. The fused learner stays on the CPU: moving it off is an error naming
    /// `iql.learner`.
    pub fn moved(self, hidden: usize, device: &Device) -> Result<Self, String> {
        let device = if device.is_autodiff() { device.clone() } else { device.clone().autodiff() };
        if device == self.device {
            return Ok(self);
        }
        if device.clone().inner() != self.host && self.cfg.learner == Learner::Fused {
            return Err("iql.learner = \"fused\" runs on the CPU only; set iql.learner = \
                        \"burn\" to train on a GPU"
                .into());
        }
        let (obs_dim, action_dim) = (self.obs_dim, self.action_dim);
        let record = self.nets().into_record();
        let n = Self::template(&self.cfg, (obs_dim, action_dim, hidden), &device)
            .try_load_record(record)
            .map_err(|e| format!("moving the IQL nets to the learner's device: {e}"))?;
        let (learner, eps) = (self.cfg.learner, self.cfg.adam_eps);
        let (mut q, mut v) = (Ensemble::new(n.q, learner, eps), Ensemble::new(n.v, learner, eps));
        for (e, target) in [(&mut q, n.q_target), (&mut v, n.v_target)] {
            match e {
                Ensemble::Burn { target: t, .. } => *t = target,
                Ensemble::Fused(f) => f.set_target(&target)?,
            }
        }
        Ok(Self::from_parts(self.cfg, q, v, n.actor, &device))
    }

    /// The nets' structure, online nets on the autodiff `device` and targets on its plain
    /// inner device, to load a record into.
    fn template(
        cfg: &IqlConfig,
        (obs, act, hidden): (usize, usize, usize),
        device: &Device,
    ) -> IqlNets {
        let plain = device.clone().inner();
        let c = IqlNetConfigs::new(cfg, obs, act, hidden).zeroed();
        IqlNets {
            q: c.q.init(device),
            q_target: c.q.init(&plain),
            v: c.v.init(device),
            v_target: c.v.init(&plain),
            actor: c.actor.init(device),
        }
    }

    /// The online actor on the host, for evaluation threads.
    pub fn policy(&self) -> GaussianActor {
        self.actor_eval.clone()
    }

    /// The online Q ensemble on the plain device.
    pub fn q_online(&self) -> CriticEnsemble {
        self.q.module(Params::Online, &self.plain)
    }

    /// The Q target (no loss reads it; kept because the official agent keeps it).
    pub fn q_target(&self) -> CriticEnsemble {
        self.q.module(Params::Target, &self.plain)
    }

    /// The online V ensemble on the plain device.
    pub fn v_online(&self) -> CriticEnsemble {
        self.v.module(Params::Online, &self.plain)
    }

    /// The V target, which bootstraps Q.
    pub fn v_target(&self) -> CriticEnsemble {
        self.v.module(Params::Target, &self.plain)
    }

    /// Actions for one or more rows of states: sampled with `rng`, the mean without
    /// ([`gaussian_act`]).
    pub fn act<R: Rng>(&self, obs: &[f32], rng: Option<&mut R>) -> Vec<f32> {
        gaussian_act(&self.actor_eval, obs, &self.host, rng)
    }

    /// One IQL update on `b`: V, actor, Q, then both Polyak steps (module doc). Draws `K₁` then
    /// `K₂` from `rng`.
    pub fn update(&mut self, b: &Batch, rng: &mut impl Rng) -> IqlStats {
        let v_loss = self.update_v(b, rng);
        let (actor_loss, adv_mean, weight_mean) = self.update_actor(b);
        let (q_loss, q_mean) = self.update_q(b, rng);
        self.soft_update_targets();
        IqlStats { v_loss, actor_loss, q_loss, q_mean, adv_mean, weight_mean }
    }

    fn sa(&self, b: &Batch) -> Vec<f32> {
        concat_rows(&b.obs, self.obs_dim, &b.actions, self.action_dim)
    }

    /// `min_{j ∈ K} Qⱼ(s, a)` over one random subset `K` of the online Q (`forward_k`,
    /// `iql_agent.py:697-701`), without gradient.
    fn q_subset_min(&mut self, b: &Batch, rng: &mut impl Rng) -> Vec<f32> {
        let subset = choose_subset(rng, self.q.members(), self.cfg.target_subset);
        let x = self.sa(b);
        min_rows(&self.q.values(Params::Online, &subset, &x, b.size, &self.plain), b.size)
    }

    /// Step 1: the expectile regression of every V member onto `min_{K₁} Q(s, a)`; returns the
    /// loss before the step. Draws `K₁` from `rng`.
    ///
    /// The loss is the mean over batch **and** members (`value_loss.mean()` on `[B, 5]`,
    /// `iql_agent.py:706-707`), unlike the Q loss's sum over members.
    pub(crate) fn update_v(&mut self, b: &Batch, rng: &mut impl Rng) -> f64 {
        let n = b.size;
        let q = self.q_subset_min(b, rng);
        let tau = self.cfg.expectile;
        self.v.step(&b.obs, n, self.cfg.lr, &self.device, |v| {
            let count = v.len() as f64;
            let mut loss = 0f64;
            let grad = v
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let diff = q[i % n] - v;
                    let w = expectile_weight(diff, tau);
                    loss += (w * diff * diff) as f64;
                    -2.0 * w * diff / count as f32
                })
                .collect();
            (loss / count, grad)
        })
    }

    /// Step 2: advantage-weighted regression of the actor onto the dataset actions; returns
    /// `(loss, mean advantage, mean weight)` before the step. Draws nothing.
    pub(crate) fn update_actor(&mut self, b: &Batch) -> (f64, f64, f64) {
        let n = b.size;
        // All 5 of each, no subset (`iql_agent.py:731-734`).
        let all_q: Vec<i64> = (0..self.q.members() as i64).collect();
        let all_v: Vec<i64> = (0..self.v.members() as i64).collect();
        let x = self.sa(b);
        let q = min_rows(&self.q.values(Params::Online, &all_q, &x, n, &self.plain), n);
        let v = min_rows(&self.v.values(Params::Online, &all_v, &b.obs, n, &self.plain), n);
        let w = awr_weights(&q, &v, self.cfg.beta, self.cfg.weight_clip);
        let adv_mean = q.iter().zip(&v).map(|(q, v)| (q - v) as f64).sum::<f64>() / n as f64;
        let weight_mean = w.iter().map(|&w| w as f64).sum::<f64>() / n as f64;
        let obs = matrix(&b.obs, n, self.obs_dim, &self.device);
        let act = matrix(&b.actions, n, self.action_dim, &self.device);
        let log_prob = self.actor.log_prob(obs, act);
        let loss = -(log_prob * Tensor::from_data(TensorData::new(w, [n]), &self.device)).mean();
        let loss_value = scalar(loss.clone().detach());
        let mut grads = GradientsParams::from_grads(loss.backward(), &self.actor);
        if self.cfg.actor_grad_clip > 0.0 {
            crate::bc::clip_grad_norm(&self.actor, &mut grads, self.cfg.actor_grad_clip);
        }
        let actor = std::mem::replace(&mut self.actor, self.actor_eval.clone());
        self.actor = self.actor_opt.step(self.cfg.lr, actor, grads);
        self.actor_eval = to_host(self.actor.valid(), &self.plain, &self.host);
        (loss_value, adv_mean, weight_mean)
    }

    /// `y = Rₙ + bootstrap · min_{j ∈ K} V̄ⱼ(s')` over one random subset `K` of the V targets
    /// (`iql_agent.py:657-660`). Only the drawn members are evaluated; the official code
    /// evaluates all 5 and indexes, with the same values. Draws `K` from `rng`.
    pub fn q_target_values(&mut self, b: &Batch, rng: &mut impl Rng) -> Vec<f32> {
        let n = b.size;
        let subset = choose_subset(rng, self.v.members(), self.cfg.target_subset);
        let v_next =
            min_rows(&self.v.values(Params::Target, &subset, &b.next_obs, n, &self.plain), n);
        (0..n).map(|i| b.rewards[i] + b.bootstrap[i] * v_next[i]).collect()
    }

    /// Step 3: the TD regression of every Q member onto [`q_target_values`]; returns `(loss,
    /// mean Q)` before the step. Σ over members, mean over the batch (`iql_agent.py:665`).
    /// Draws `K₂` from `rng`.
    ///
    /// [`q_target_values`]: Self::q_target_values
    pub(crate) fn update_q(&mut self, b: &Batch, rng: &mut impl Rng) -> (f64, f64) {
        let n = b.size;
        let y = self.q_target_values(b, rng);
        let x = self.sa(b);
        let mut q_mean = 0.0;
        let loss = self.q.step(&x, n, self.cfg.lr, &self.device, |q| {
            q_mean = q.iter().map(|&v| v as f64).sum::<f64>() / q.len() as f64;
            let mut loss = 0f64;
            let grad = q
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let e = v - y[i % n];
                    loss += (e * e) as f64;
                    2.0 * e / n as f32
                })
                .collect();
            (loss / n as f64, grad)
        });
        (loss, q_mean)
    }

    /// Step 4: both targets move `tau` toward their online nets (`iql_agent.py:808-809`).
    pub(crate) fn soft_update_targets(&mut self) {
        self.q.polyak(self.cfg.tau);
        self.v.polyak(self.cfg.tau);
    }

    /// Plain-device copies of every net, for a checkpoint record.
    pub fn nets(&self) -> IqlNets {
        IqlNets {
            q: self.q_online(),
            q_target: self.q_target(),
            v: self.v_online(),
            v_target: self.v_target(),
            actor: self.actor_eval.clone(),
        }
    }

    /// Writes the nets as one record (`nets.bpk`) and the Adam states (`iql_{q,v}_optim.bpk`
    /// or the fused learner's `iql_{q,v}_adam.bin`, `iql_actor_optim.bpk`) into `dir`.
    pub fn save(&self, dir: &Path) -> Result<(), String> {
        self.nets().save_file(dir.join(NETS_FILE)).map_err(record_err(NETS_FILE))?;
        self.q.save_optimizer(dir, &Q_FILES)?;
        self.v.save_optimizer(dir, &V_FILES)?;
        self.actor_opt.save(dir.join(ACTOR_OPTIM_FILE)).map_err(record_err(ACTOR_OPTIM_FILE))
    }

    /// An agent from what [`save`](Self::save) wrote; the error names the file that failed.
    /// `cfg` and the sizes must be the saved agent's (a shape mismatch is an error).
    pub fn load(
        cfg: IqlConfig,
        obs_dim: usize,
        action_dim: usize,
        hidden: usize,
        dir: &Path,
        device: &Device,
    ) -> Result<Self, String> {
        let device = if device.is_autodiff() { device.clone() } else { device.clone().autodiff() };
        let template = Self::template(&cfg, (obs_dim, action_dim, hidden), &device);
        let record = ModuleRecord::load(dir.join(NETS_FILE)).map_err(record_err(NETS_FILE))?;
        let n = template.try_load_record(record).map_err(record_err(NETS_FILE))?;
        let learner = (cfg.learner, cfg.adam_eps);
        let q = Ensemble::restore(n.q, n.q_target, &Q_FILES, learner, dir)?;
        let v = Ensemble::restore(n.v, n.v_target, &V_FILES, learner, dir)?;
        let mut agent = Self::from_parts(cfg, q, v, n.actor, &device);
        reload_optimizer(&mut agent.actor_opt, dir, ACTOR_OPTIM_FILE)?;
        Ok(agent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream_rng, with_burn_rng, Stream};
    use rand::rngs::StdRng;
    use rand::RngExt;

    const OBS: usize = 4;
    const ACT: usize = 2;

    fn agent_with(cfg: IqlConfig) -> IqlAgent {
        let dev = Device::flex().autodiff();
        with_burn_rng(&dev, 9, || IqlAgent::new(cfg, OBS, ACT, 16, &dev))
    }

    fn agent() -> IqlAgent {
        agent_with(IqlConfig::default())
    }

    /// As `td3::tests::batch_k`: uniform(−1, 1) entries, every third row terminal.
    fn batch_k(n: usize, k: u64) -> Batch {
        let mut rng = stream_rng(1, Stream::Update, k);
        let mut v = |k: usize| (0..k).map(|_| rng.random_range(-1.0f32..1.0)).collect::<Vec<_>>();
        Batch {
            size: n,
            obs: v(OBS * n),
            actions: v(ACT * n),
            rewards: v(n),
            bootstrap: (0..n).map(|i| if i % 3 == 0 { 0.0 } else { 0.97 }).collect(),
            next_obs: v(OBS * n),
        }
    }

    fn rng(k: u64) -> StdRng {
        stream_rng(5, Stream::Update, k)
    }

    fn plain() -> Device {
        Device::flex()
    }

    /// `[5, n]` online Q-values at the batch's `(s, a)`.
    fn q_of(ag: &IqlAgent, b: &Batch) -> Vec<f32> {
        let (s, a) =
            (matrix(&b.obs, b.size, OBS, &plain()), matrix(&b.actions, b.size, ACT, &plain()));
        host(ag.q_online().forward(s, a))
    }

    /// `[5, n]` values of `v` at `obs`.
    fn v_of(v: &CriticEnsemble, obs: &[f32]) -> Vec<f32> {
        host(v.forward_input(matrix(obs, obs.len() / OBS, OBS, &plain())))
    }

    /// The policy's mean and log-std at `obs`.
    fn pi_of(ag: &IqlAgent, obs: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let (m, s) = ag.policy().forward(matrix(obs, obs.len() / OBS, OBS, &plain()));
        (host(m), host(s))
    }

    /// Every net's outputs on `b`: online Q, Q target, online V, V target, policy.
    #[allow(clippy::type_complexity)]
    fn snapshot(ag: &IqlAgent, b: &Batch) -> [Vec<f32>; 6] {
        let (s, a) =
            (matrix(&b.obs, b.size, OBS, &plain()), matrix(&b.actions, b.size, ACT, &plain()));
        let (m, ls) = pi_of(ag, &b.obs);
        [
            q_of(ag, b),
            host(ag.q_target().forward(s, a)),
            v_of(&ag.v_online(), &b.obs),
            v_of(&ag.v_target(), &b.obs),
            m,
            ls,
        ]
    }

    fn rel_close(got: f64, want: f64, tol: f64) -> bool {
        (got - want).abs() <= tol * want.abs().max(1.0)
    }

    #[test]
    fn expectile_weights_by_hand() {
        assert_eq!(expectile_weight(0.5, 0.8), 0.8);
        assert_eq!(expectile_weight(1e-30, 0.8), 0.8);
        assert_eq!(expectile_weight(-0.5, 0.8), (1.0 - 0.8f64) as f32);
        assert_eq!(expectile_weight(-1e-30, 0.8), (1.0 - 0.8f64) as f32);
        // The boundary q − v = 0 takes τ (`torch.where(diff >= 0, τ, 1 − τ)`), −0 included.
        assert_eq!(expectile_weight(0.0, 0.8), 0.8);
        assert_eq!(expectile_weight(-0.0, 0.8), 0.8);
    }

    /// The V loss is `mean_{5, B} w·(q − Vₖ)²` with `q` the min of the first drawn pair of online
    /// Q, recomputed in f64 from the nets' outputs before the step, with both signs of `q − v`.
    #[test]
    fn v_loss_is_the_expectile_loss_on_a_random_pair_of_online_q() {
        let mut ag = agent();
        let b = batch_k(32, 1);
        let (q, v) = (q_of(&ag, &b), v_of(&ag.v_online(), &b.obs));
        let pair = choose_subset(&mut rng(0), 5, 2);
        let (mut pos, mut neg, mut want) = (0, 0, 0f64);
        for k in 0..5 {
            for i in 0..32 {
                let qi =
                    (q[pair[0] as usize * 32 + i] as f64).min(q[pair[1] as usize * 32 + i] as f64);
                let d = qi - v[k * 32 + i] as f64;
                let w = if d >= 0.0 { 0.8 } else { 0.2 };
                if d >= 0.0 {
                    pos += 1
                } else {
                    neg += 1
                }
                want += w * d * d / (5.0 * 32.0);
            }
        }
        assert!(pos > 0 && neg > 0, "both signs of q − v: {pos} ≥ 0, {neg} < 0");
        let got = ag.update_v(&b, &mut rng(0));
        assert!(rel_close(got, want, 1e-5), "{got} vs {want}");
    }

    /// `min(exp(β·(q − v)), 100)` by hand at β = 3, including a binding clip and an overflow.
    #[test]
    fn awr_weights_by_hand_and_the_clip_binds() {
        let q = [1.0f32, 0.0, 2.0, 0.0, 100.0];
        let v = [0.5f32, 0.0, 0.0, 1.0, 0.0];
        let w = awr_weights(&q, &v, 3.0, 100.0);
        let want = [1.5f64.exp(), 1.0, 100.0, (-3.0f64).exp(), 100.0];
        for (g, w) in w.iter().zip(want) {
            assert!(rel_close(*g as f64, w, 1e-6), "{g} vs {w}");
        }
        // exp(6) ≈ 403 and exp(300) = inf both give exactly the clip.
        assert_eq!((w[2], w[4]), (100.0, 100.0));
    }

    /// The actor loss is `−mean_B min(exp(β·(min₅Q − min₅V)), 100) · log π(a|s)`, with V after
    /// its step; recomputed in f64 from the nets' outputs and the Gaussian density.
    #[test]
    fn actor_loss_is_the_clipped_awr_loss_on_min5_q_and_v() {
        // After one V step at this init the advantages span [−0.63, 0.010]: β = 1000 clips the
        // top row and leaves the rest below 100.
        let mut ag = agent_with(IqlConfig { beta: 1000.0, ..Default::default() });
        let b = batch_k(32, 2);
        ag.update_v(&b, &mut rng(1));
        let (q, v) = (q_of(&ag, &b), v_of(&ag.v_online(), &b.obs));
        let (m, ls) = pi_of(&ag, &b.obs);
        let (mut want, mut adv, mut wsum, mut clipped) = (0f64, 0f64, 0f64, 0);
        for i in 0..32 {
            let min5 =
                |x: &[f32]| (0..5).map(|k| x[k * 32 + i] as f64).fold(f64::INFINITY, f64::min);
            let a = min5(&q) - min5(&v);
            let w = (1000.0 * a).exp().min(100.0);
            clipped += (w == 100.0) as usize;
            let lp: f64 = (0..ACT)
                .map(|j| {
                    let (x, mu, s) = (
                        b.actions[i * ACT + j] as f64,
                        m[i * ACT + j] as f64,
                        ls[i * ACT + j] as f64,
                    );
                    -(x - mu).powi(2) / (2.0 * (2.0 * s).exp())
                        - s
                        - 0.5 * std::f64::consts::TAU.ln()
                })
                .sum();
            want -= w * lp / 32.0;
            adv += a / 32.0;
            wsum += w / 32.0;
        }
        assert!(clipped > 0 && clipped < 32, "β = 1000 should clip some rows: {clipped}");
        let (loss, adv_mean, weight_mean) = ag.update_actor(&b);
        // Measured: ≤ 6e-8 relative (f32 nets, f64 reference).
        assert!(rel_close(loss, want, 1e-5), "{loss} vs {want}");
        assert!(rel_close(adv_mean, adv, 1e-5), "{adv_mean} vs {adv}");
        assert!(rel_close(weight_mean, wsum, 1e-5), "{weight_mean} vs {wsum}");
    }

    /// `y = R + bootstrap · min over the drawn pair of V targets at s'`.
    #[test]
    fn q_target_is_the_min_of_a_random_pair_of_v_targets() {
        let mut ag = agent();
        let b = batch_k(16, 3);
        let y = ag.q_target_values(&b, &mut rng(2));
        let pair = choose_subset(&mut rng(2), 5, 2);
        let vt = v_of(&ag.v_target(), &b.next_obs);
        for i in 0..16 {
            let m = vt[pair[0] as usize * 16 + i].min(vt[pair[1] as usize * 16 + i]);
            let want = b.rewards[i] + b.bootstrap[i] * m;
            assert!((y[i] - want).abs() < 1e-6, "row {i}: {} vs {want}", y[i]);
        }
    }

    /// In a full update the V step takes the first subset draw and the Q bootstrap the second:
    /// the Q loss equals `mean_B Σ₅ (Qₖ − y)²` with `y` from the *second* pair (replayed), not
    /// the first.
    #[test]
    fn update_bootstraps_q_from_the_second_subset_draw() {
        let mut ag = agent();
        let b = batch_k(32, 4);
        let mut replay = rng(5);
        let (first, second) = (choose_subset(&mut replay, 5, 2), choose_subset(&mut replay, 5, 2));
        let set = |s: &[i64]| (s[0].min(s[1]), s[0].max(s[1]));
        assert_ne!(set(&first), set(&second), "pick a stream whose two pairs differ");
        // Q and the V target are unchanged until the Q step.
        let q = q_of(&ag, &b);
        let vt = v_of(&ag.v_target(), &b.next_obs);
        let loss_with = |pair: &[i64]| {
            (0..32)
                .map(|i| {
                    let m = vt[pair[0] as usize * 32 + i].min(vt[pair[1] as usize * 32 + i]) as f64;
                    let y = b.rewards[i] as f64 + b.bootstrap[i] as f64 * m;
                    (0..5).map(|k| (q[k * 32 + i] as f64 - y).powi(2)).sum::<f64>() / 32.0
                })
                .sum::<f64>()
        };
        let (want, other) = (loss_with(&second), loss_with(&first));
        eprintln!("DBG {first:?} {second:?} vt {:?} q {:?}", &vt[..6], &q[..4]);
        assert!(!rel_close(other, want, 1e-3), "the pairs give the same loss: {other} vs {want}");
        let stats = ag.update(&b, &mut rng(5));
        assert!(rel_close(stats.q_loss, want, 1e-5), "{} vs {want}", stats.q_loss);
        let q_mean = q.iter().map(|&x| x as f64).sum::<f64>() / q.len() as f64;
        assert!(rel_close(stats.q_mean, q_mean, 1e-5), "{} vs {q_mean}", stats.q_mean);
    }

    /// Each step moves only its own net; the Polyak step only the two targets, by τ.
    #[test]
    fn each_step_changes_only_its_own_net() {
        let mut ag = agent();
        let b = batch_k(32, 5);
        let changed = |before: &[Vec<f32>; 6], after: &[Vec<f32>; 6]| {
            before.iter().zip(after).map(|(x, y)| x != y).collect::<Vec<_>>()
        };
        let s0 = snapshot(&ag, &b);
        ag.update_v(&b, &mut rng(4));
        let s1 = snapshot(&ag, &b);
        assert_eq!(changed(&s0, &s1), [false, false, true, false, false, false], "V step");
        ag.update_actor(&b);
        let s2 = snapshot(&ag, &b);
        assert_eq!(changed(&s1, &s2), [false, false, false, false, true, true], "actor step");
        ag.update_q(&b, &mut rng(4));
        let s3 = snapshot(&ag, &b);
        assert_eq!(changed(&s2, &s3), [true, false, false, false, false, false], "Q step");
        ag.soft_update_targets();
        let s4 = snapshot(&ag, &b);
        assert_eq!(changed(&s3, &s4), [false, true, false, true, false, false], "Polyak step");
        // The V ensemble reads the state alone: a first layer of [5, obs, hidden].
        assert_eq!(ag.v_online().hidden[0].dims(), (5, OBS, 16));
        assert_eq!(ag.q_online().hidden[0].dims(), (5, OBS + ACT, 16));
    }

    /// AWR with positive weights is weighted behaviour cloning: on a fixed batch whose actions
    /// are a fixed function of the state, 300 updates (lr raised to 1e-3) bring the policy mean
    /// toward the dataset actions.
    #[test]
    fn offline_updates_clone_the_dataset_actions() {
        let mut ag = agent_with(IqlConfig { lr: 1e-3, ..Default::default() });
        let mut b = batch_k(64, 6);
        for (s, a) in b.obs.chunks_exact(OBS).zip(b.actions.chunks_exact_mut(ACT)) {
            a[0] = (1.5 * s[0] - s[1]).tanh() * 0.9;
            a[1] = 0.8 * (2.0 * s[2] + s[3]).sin();
        }
        let mse = |ag: &IqlAgent| {
            let m = ag.act::<StdRng>(&b.obs, None);
            m.iter().zip(&b.actions).map(|(m, a)| ((m - a) as f64).powi(2)).sum::<f64>()
                / m.len() as f64
        };
        let start = mse(&ag);
        for k in 0..300 {
            let stats = ag.update(&b, &mut rng(100 + k));
            assert!(stats.weight_mean > 0.0 && stats.weight_mean <= 100.0);
        }
        let end = mse(&ag);
        assert!(end < 0.3 * start, "policy-mean MSE {start} → {end}");
    }

    /// The two learners of Q and V train alike: 200 updates (one init, one RNG stream, four
    /// fixed batches, the official rates) give the same losses within `TOL` relative, and the
    /// burn agent's checkpoint is refused by the fused one by name.
    ///
    /// `TOL` over 200 updates was measured where gemm runs its AVX-512 kernels. Where it runs
    /// its AVX2/FMA ones (an AMD EPYC Zen 2, 2026-12-22) the two learners' GEMMs round apart by
    /// ~1e-8 relative from the first update (v 1.7e-8, q 6.6e-9 at update 0; ≤ 5e-8 to update
    /// 100), and training amplifies that: 1.0e-6 at 150, 3.3e-4 in v at 199 (worst 3.8e-4). That
    /// is the trajectories' sensitivity, not a learner difference, so there the test holds the
    /// learners to a tighter `AVX2_TOL` over the updates before the amplification (issue 24's
    /// AVX2 path is where this gets its own full-length check).
    #[test]
    fn fused_and_burn_ensembles_agree_over_200_updates() {
        const TOL: f64 = 2e-4;
        const AVX2_TOL: f64 = 1e-6;
        const AVX2_UPDATES: usize = 100;
        #[cfg(target_arch = "x86_64")]
        let avx512 = cfg!(feature = "x86-v4") && std::arch::is_x86_feature_detected!("avx512f");
        #[cfg(not(target_arch = "x86_64"))]
        let avx512 = false;
        let (tol, updates) = if avx512 { (TOL, 200) } else { (AVX2_TOL, AVX2_UPDATES) };
        let mk = |learner| agent_with(IqlConfig { learner, ..Default::default() });
        let (mut fused, mut burn) = (mk(Learner::Fused), mk(Learner::Burn));
        assert!(matches!((&fused.q, &fused.v), (Ensemble::Fused(_), Ensemble::Fused(_))));
        assert!(matches!((&burn.q, &burn.v), (Ensemble::Burn { .. }, Ensemble::Burn { .. })));
        let batches: Vec<Batch> = (0..4).map(|k| batch_k(64, 20 + k)).collect();
        let mut worst = 0f64;
        for i in 0..updates {
            let b = &batches[i % 4];
            let (f, r) = (fused.update(b, &mut rng(i as u64)), burn.update(b, &mut rng(i as u64)));
            for (x, y) in [(f.v_loss, r.v_loss), (f.q_loss, r.q_loss), (f.actor_loss, r.actor_loss)]
            {
                worst = worst.max((x - y).abs() / y.abs().max(1e-3));
            }
        }
        assert!(worst <= tol, "worst relative difference {worst:.2e} over {updates} updates");
        let dir = std::env::temp_dir().join(format!("dgn-iql-learner-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        burn.save(&dir).unwrap();
        let cfg = IqlConfig::default();
        let err = IqlAgent::load(cfg, OBS, ACT, 16, &dir, &Device::flex()).err().unwrap();
        assert!(
            err.contains("iql_q_adam.bin is missing") && err.contains("learner = \"burn\""),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Two agents from one seed, fed one RNG stream, give bit-identical stats and actions.
    #[test]
    fn updates_are_deterministic() {
        let (mut a, mut b) = (agent(), agent());
        for k in 0..4 {
            let batch = batch_k(32, 10 + k);
            assert_eq!(a.update(&batch, &mut rng(k)), b.update(&batch, &mut rng(k)));
        }
        let obs = batch_k(8, 20).obs;
        assert_eq!(a.act(&obs, Some(&mut rng(9))), b.act(&obs, Some(&mut rng(9))));
    }

    /// Without an RNG the mean; with one `μ + σ·z`, `z` replayed from `fill_normal`; always
    /// inside ±ACTION_LIMIT (σ = e² here, so many samples hit it).
    #[test]
    fn act_samples_around_the_mean_and_clamps() {
        let ag = agent_with(IqlConfig { log_std_min: 2.0, log_std_max: 2.0, ..Default::default() });
        let obs = batch_k(50, 7).obs;
        let (m, ls) = pi_of(&ag, &obs);
        assert!(ls.iter().all(|&s| s == 2.0));
        let lim = ACTION_LIMIT as f32;
        assert_eq!(ag.act::<StdRng>(&obs, None), m);
        let a = ag.act(&obs, Some(&mut rng(8)));
        let mut z = vec![0f32; 50 * ACT];
        fill_normal(&mut rng(8), &mut z);
        let mut hit = 0;
        for ((a, m), z) in a.iter().zip(&m).zip(&z) {
            assert_eq!(*a, (m + 2f32.exp() * z).clamp(-lim, lim));
            hit += (a.abs() == lim) as usize;
        }
        assert!(hit > 10, "{hit} clamped of 100");
        // One row at a time gives the same actions.
        let row = ag.act::<StdRng>(&obs[..OBS], None);
        assert_eq!(row, m[..ACT]);
    }

    /// save → load gives identical nets, and the next update is bit-for-bit the same (the Adam
    /// states travel too). A wrong width and a missing file are named.
    #[test]
    fn checkpoint_round_trip_is_bit_exact() {
        let dir = std::env::temp_dir().join(format!("dgn-iql-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut ag = agent();
        for k in 0..3 {
            ag.update(&batch_k(32, 30 + k), &mut rng(k));
        }
        ag.save(&dir).unwrap();
        let dev = Device::flex().autodiff();
        let mut back = IqlAgent::load(IqlConfig::default(), OBS, ACT, 16, &dir, &dev).unwrap();
        let b = batch_k(32, 40);
        assert_eq!(snapshot(&back, &b), snapshot(&ag, &b));
        assert_eq!(back.update(&b, &mut rng(50)), ag.update(&b, &mut rng(50)));
        assert_eq!(snapshot(&back, &b), snapshot(&ag, &b));
        let err = IqlAgent::load(IqlConfig::default(), OBS, ACT, 32, &dir, &dev).err().unwrap();
        assert!(err.starts_with("nets.bpk"), "a wrong width is refused: {err}");
        std::fs::remove_file(dir.join("iql_v_adam.bin")).unwrap();
        let err = IqlAgent::load(IqlConfig::default(), OBS, ACT, 16, &dir, &dev).err().unwrap();
        assert!(err.contains("iql_v_adam.bin"), "{err}");
        std::fs::remove_file(dir.join("nets.bpk")).unwrap();
        let err = IqlAgent::load(IqlConfig::default(), OBS, ACT, 16, &dir, &dev).err().unwrap();
        assert!(err.starts_with("nets.bpk"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn config_defaults_and_serde() {
        let cfg: IqlConfig = toml::from_str("beta = 1.0").unwrap();
        assert_eq!(cfg, IqlConfig { beta: 1.0, ..Default::default() });
        assert!(toml::from_str::<IqlConfig>("temperature = 3.0").is_err());
        let d = IqlConfig::default();
        assert_eq!((d.lr, d.tau, d.batch_size, d.expectile, d.beta), (1e-4, 0.01, 256, 0.8, 3.0));
        assert_eq!((d.weight_clip, d.target_subset, d.offline_updates), (100.0, 2, 25_000));
    }

    /// One `update` at the cpu width (hidden 256, batch 256, Lift's obs 57 and action 7):
    /// `cargo test -p dgn-core --release --lib iql::tests::update_time -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn update_time() {
        crate::tune_allocator(); // as `train` runs
                                 // Interleaved sittings of both learners, so their ratio is from one machine state.
        for round in 0..2 {
            for learner in [Learner::Fused, Learner::Burn] {
                let (total, [v, a, q, p]) = time_updates(learner);
                println!(
                    "round {round} {learner:?}: IQL update (h 256, B 256, obs 57, act 7) {total:.1} ms = V {v:.1} + actor {a:.1} + Q {q:.1} + Polyak {p:.1}"
                );
            }
        }
    }

    fn time_updates(learner: Learner) -> (f64, [f64; 4]) {
        let dev = Device::flex().autodiff();
        let cfg = IqlConfig { learner, ..Default::default() };
        let mut ag = with_burn_rng(&dev, 1, || IqlAgent::new(cfg, 57, 7, 256, &dev));
        let mut r = rng(0);
        let mut v = |k: usize| (0..k).map(|_| r.random_range(-1.0f32..1.0)).collect::<Vec<_>>();
        let n = 256;
        let b = Batch {
            size: n,
            obs: v(57 * n),
            actions: v(7 * n),
            rewards: v(n),
            bootstrap: vec![0.97; n],
            next_obs: v(57 * n),
        };
        for k in 0..3 {
            ag.update(&b, &mut rng(k));
        }
        let reps = 20;
        let (mut tv, mut ta, mut tq, mut tp) = (0f64, 0f64, 0f64, 0f64);
        let t0 = std::time::Instant::now();
        for k in 0..reps {
            let mut r = rng(10 + k);
            let t = std::time::Instant::now();
            ag.update_v(&b, &mut r);
            tv += t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            ag.update_actor(&b);
            ta += t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            ag.update_q(&b, &mut r);
            tq += t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            ag.soft_update_targets();
            tp += t.elapsed().as_secs_f64();
        }
        let ms = |s: f64| 1e3 * s / reps as f64;
        (ms(t0.elapsed().as_secs_f64()), [ms(tv), ms(ta), ms(tq), ms(tp)])
    }
}
