//! Behaviour cloning: the `bc` method and IBRL's reference policy (`train_bc.py:18-161`,
//! `bc/bc_policy.py:110-167`).
//!
//! ```text
//! for epoch in 1..=epochs:                      # 10 Lift/Can, 20 Square, 30 ToolHang
//!     for _ in 0..10_000:                        # epoch_len
//!         B ← 256 (s, a) uniform over every demo timestep
//!         L = mean_B ‖π(s) − a‖²                 # summed over action dims
//!         g ← clip_grad_norm(∇L, 100);  Adam(1e-4)
//!     evaluate (50 episodes, deterministic);  keep the best
//! ```
//!
//! The official TopkSaver keeps the top 2 and the README loads its slot `model0.pt`, which is
//! not always the best (`saver.py:34-45`). We write `best.bpk` (highest success, earliest on
//! ties) and `last.bpk`; [`BcSelect`] says which one IBRL loads.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::fused::actor::FusedActor;
use crate::fused::adam::AdamHyper;
use crate::fused::Params;
use crate::learner::Learner;
use crate::nets::{dropout_mask_values, dropout_masks, Actor};
use crate::tensors::{host, matrix, scalar};
use crate::trajectory::Trajectory;

/// Which BC checkpoint a consumer (IBRL) loads.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BcSelect {
    /// The epoch with the highest evaluation success (the earliest on ties).
    #[default]
    Best,
    /// The final epoch.
    Last,
}

/// BC training, with the official values (`train_bc.py:18-48`, the fork's
/// `robomimic_bc/*_state.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BcConfig {
    /// Epochs of `epoch_len` gradient steps (`num_epoch`: 10 Lift/Can, 20 Square, 30 ToolHang;
    /// fewer gives Fig. 4's underfit BC).
    pub epochs: usize,
    /// Gradient steps per epoch (one evaluation after each).
    pub epoch_len: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Adam epsilon.
    pub adam_eps: f64,
    /// Minibatch size.
    pub batch_size: usize,
    /// Global gradient-norm clip (`grad_clip`; the code default is 5, the configs set 100).
    pub grad_clip: f64,
    /// Dropout of the hidden layers: 0 in the DGN fork, 0.5 upstream.
    pub dropout: f64,
    /// Demos to clone (`num_data`: Lift 10, Can 10, Square 50, ToolHang 200); 0 = `demos.num`.
    pub num_demos: usize,
    /// Evaluation episodes after each epoch (50 in `train_bc.py`).
    pub eval_episodes: usize,
    /// Length of those evaluation episodes: `eval_episode_len` 300 (`bc/dataset.py:26,186`;
    /// ToolHang's BC yaml sets 900), longer than the RL task horizon (200 on Lift). It decides
    /// which epoch is `bc_best`, and so which BC policy IBRL gets. The env factory must allow it
    /// ([`TrainConfig::env_horizon`](crate::TrainConfig::env_horizon)).
    pub eval_horizon: usize,
    /// Which checkpoint IBRL loads.
    pub select: BcSelect,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self {
            epochs: 10,
            epoch_len: 10_000,
            lr: 1e-4,
            adam_eps: 1e-8,
            batch_size: 256,
            grad_clip: 100.0,
            dropout: 0.0,
            num_demos: 0,
            eval_episodes: 50,
            eval_horizon: 300,
            select: BcSelect::Best,
        }
    }
}

/// Every (state, action) pair of a set of full demos, for uniform minibatches.
pub struct DemoPairs {
    obs: Vec<f32>,
    actions: Vec<f32>,
    obs_dim: usize,
    action_dim: usize,
}

impl DemoPairs {
    pub fn new(demos: &[Trajectory]) -> Self {
        let (obs_dim, action_dim) = demos.first().map_or((0, 0), |d| (d.obs_dim, d.action_dim));
        let obs = demos.iter().flat_map(|d| d.obs.iter().copied()).collect();
        let actions = demos.iter().flat_map(|d| d.actions.iter().copied()).collect();
        Self { obs, actions, obs_dim, action_dim }
    }

    pub fn len(&self) -> usize {
        self.actions.len() / self.action_dim.max(1)
    }

    /// `n` pairs drawn uniformly with replacement into `(obs, actions)`.
    pub fn sample(&self, rng: &mut impl Rng, n: usize, obs: &mut Vec<f32>, act: &mut Vec<f32>) {
        obs.clear();
        act.clear();
        let (od, ad) = (self.obs_dim, self.action_dim);
        for _ in 0..n {
            let i = rng.random_range(0..self.len());
            obs.extend_from_slice(&self.obs[i * od..(i + 1) * od]);
            act.extend_from_slice(&self.actions[i * ad..(i + 1) * ad]);
        }
    }
}

/// The BC policy under training, on the fused learner or burn (dropout masks from `rng` on
/// both).
#[allow(clippy::large_enum_variant)] // one per run
pub enum BcLearner {
    Fused(Box<FusedActor>),
    Burn { net: Actor, opt: ModuleOptimizer, device: Device },
}

impl BcLearner {
    /// Around an initialised policy (on an autodiff device for the burn learner). burn
    /// initialises parameters lazily, so call it where the net's RNG is seeded
    /// ([`crate::rng::with_burn_rng`]).
    pub fn new(cfg: &BcConfig, net: Actor, learner: Learner) -> Self {
        let hyper = AdamHyper::with_epsilon(cfg.adam_eps as f32);
        match (learner, FusedActor::from_modules(&net, &net, hyper)) {
            (Learner::Fused, Ok(f)) => BcLearner::Fused(Box::new(f)),
            _ => {
                let device = net.devices().into_iter().next().expect("a module device");
                let _ = net.valid(); // materialise the lazily initialised parameters here
                let opt = AdamConfig::new().with_epsilon(cfg.adam_eps as f32).init();
                BcLearner::Burn { net, opt, device }
            }
        }
    }

    /// One clipped Adam step on `mean_B ‖π(s) − a‖²`; returns the loss. `rng` draws the dropout
    /// masks (burn learner with dropout).
    pub fn step(
        &mut self,
        cfg: &BcConfig,
        obs: &[f32],
        actions: &[f32],
        rows: usize,
        rng: &mut impl Rng,
    ) -> f64 {
        match self {
            BcLearner::Fused(f) => {
                let p = f.dropout();
                let masks = (p > 0.0).then(|| {
                    let (w, l) = (f.dims_hidden(), f.hidden_layers());
                    dropout_mask_values(rng, p, rows, w, l)
                });
                let mu = f.forward_masked(Params::Online, obs, rows, masks.as_deref());
                let (loss, d_mu) = mse_grad(&mu, actions, rows);
                f.step_untargeted(obs, &d_mu, cfg.lr, Some(cfg.grad_clip));
                loss
            }
            BcLearner::Burn { net, opt, device } => {
                let (od, ad) = net.dims();
                let x = matrix(obs, rows, od, device);
                let p = net.dropout_prob();
                let mu = if p > 0.0 {
                    let masks =
                        dropout_masks(rng, p, rows, net.hidden_width(), net.hidden.len(), device);
                    net.forward_with_masks(x, &masks)
                } else {
                    net.forward(x)
                };
                let a = matrix(actions, rows, ad, device);
                let loss = (mu - a).square().sum().div_scalar(rows as f64);
                let value = scalar(loss.clone().detach());
                let mut grads = GradientsParams::from_grads(loss.backward(), &*net);
                clip_grad_norm(&*net, &mut grads, cfg.grad_clip);
                let old = std::mem::replace(net, net.clone());
                *net = opt.step(cfg.lr, old, grads);
                value
            }
        }
    }

    /// The policy as a module on the plain device.
    pub fn policy(&self, plain: &Device) -> Actor {
        match self {
            BcLearner::Fused(f) => f.to_module(Params::Online, plain),
            BcLearner::Burn { net, .. } => net.valid(),
        }
    }
}

/// `(mean_B ‖μ − a‖², its gradient in μ)`: BC's loss, no clamp (`bc_policy.py:160-167`).
pub fn mse_grad(mu: &[f32], actions: &[f32], rows: usize) -> (f64, Vec<f32>) {
    let scale = 2.0 / rows as f32;
    let loss = mu.iter().zip(actions).map(|(m, a)| ((m - a) as f64).powi(2)).sum::<f64>();
    let grad = mu.iter().zip(actions).map(|(m, a)| scale * (m - a)).collect();
    (loss / rows as f64, grad)
}

/// `torch.nn.utils.clip_grad_norm_`: every gradient scaled by `max / (‖g‖₂ + 1e-6)` when that
/// is below 1, `‖g‖₂` over all parameters together (burn's own clipping is per tensor).
/// Returns the norm before clipping.
pub fn clip_grad_norm<M: Module>(module: &M, grads: &mut GradientsParams, max: f64) -> f64 {
    struct SumSq<'a>(&'a GradientsParams, f64);
    impl ModuleVisitor for SumSq<'_> {
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            if let Some(g) = self.0.get::<D>(p.id) {
                self.1 += scalar(g.square().sum());
            }
        }
    }
    struct Scale<'a>(&'a mut GradientsParams, f64);
    impl ModuleVisitor for Scale<'_> {
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            if let Some(g) = self.0.remove::<D>(p.id) {
                self.0.register(p.id, g.mul_scalar(self.1));
            }
        }
    }
    let mut sum = SumSq(grads, 0.0);
    module.visit(&mut sum);
    let norm = sum.1.sqrt();
    let scale = max / (norm + 1e-6);
    if scale < 1.0 {
        module.visit(&mut Scale(grads, scale));
    }
    norm
}

/// `π(s)` of a BC policy for host states.
pub fn act(policy: &Actor, obs: &[f32], rows: usize, device: &Device) -> Vec<f32> {
    let (od, _) = policy.dims();
    host(policy.forward(matrix(obs, rows, od, device)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::ActorConfig;
    use crate::rng::{stream_rng, with_burn_rng, Stream};

    fn demos() -> Vec<Trajectory> {
        // Action = a fixed function of the state, so BC can fit it.
        let mut rng = stream_rng(4, Stream::WarmUp, 0);
        (0..4)
            .map(|_| {
                let mut t = Trajectory::new(3, 2);
                for _ in 0..25 {
                    let s: Vec<f32> = (0..3).map(|_| rng.random_range(-1.0..1.0)).collect();
                    let a = [0.5 * s[0] - 0.3 * s[1], 0.4 * s[2]];
                    t.push(&s, &a, 0.0);
                }
                t
            })
            .collect()
    }

    fn learner_with(learner: Learner, dropout: f64) -> (BcLearner, BcConfig) {
        let cfg = BcConfig { lr: 3e-3, dropout, ..Default::default() };
        let dev = Device::flex().autodiff();
        // burn initialises parameters lazily, at first use: build the learner under the lock.
        let l = with_burn_rng(&dev, 5, || {
            let net = ActorConfig::new(3, 2).with_hidden(32).with_dropout(dropout).init(&dev);
            BcLearner::new(&cfg, net, learner)
        });
        (l, cfg)
    }

    /// Both learners fit the demo actions, and agree step for step without dropout.
    #[test]
    fn bc_fits_the_demos_on_both_learners() {
        let pairs = DemoPairs::new(&demos());
        assert_eq!(pairs.len(), 100);
        let (mut fused, cfg) = learner_with(Learner::Fused, 0.0);
        let (mut burn, _) = learner_with(Learner::Burn, 0.0);
        assert!(matches!(fused, BcLearner::Fused(_)) && matches!(burn, BcLearner::Burn { .. }));
        let (mut o, mut a) = (Vec::new(), Vec::new());
        let (mut first, mut last) = (0.0, 0.0);
        for k in 0..300 {
            let mut rng = stream_rng(1, Stream::Update, k);
            pairs.sample(&mut rng, 64, &mut o, &mut a);
            let lf = fused.step(&cfg, &o, &a, 64, &mut rng);
            let lb = burn.step(&cfg, &o, &a, 64, &mut rng);
            assert!((lf - lb).abs() <= 1e-3 * lb.max(1e-3), "step {k}: {lf} vs {lb}");
            if k == 0 {
                first = lb;
            }
            last = lb;
        }
        assert!(last < 0.1 * first, "BC loss {first} → {last}");
        let plain = Device::flex();
        let (pf, pb) = (fused.policy(&plain), burn.policy(&plain));
        let x = &pairs.obs[..30];
        let (af, ab) = (act(&pf, x, 10, &plain), act(&pb, x, 10, &plain));
        assert!(af.iter().zip(&ab).all(|(f, b)| (f - b).abs() < 1e-3));
    }

    /// A dropout policy trains on either learner with masks from the given stream: the same
    /// run twice gives the same losses, and the two learners agree step for step.
    #[test]
    fn dropout_bc_is_reproducible_on_both_learners() {
        let pairs = DemoPairs::new(&demos());
        let run = |learner| {
            let (mut l, cfg) = learner_with(learner, 0.5);
            let (mut o, mut a) = (Vec::new(), Vec::new());
            (0..20)
                .map(|k| {
                    let mut rng = stream_rng(2, Stream::Update, k);
                    pairs.sample(&mut rng, 32, &mut o, &mut a);
                    l.step(&cfg, &o, &a, 32, &mut rng)
                })
                .collect::<Vec<_>>()
        };
        let (f, b) = (run(Learner::Fused), run(Learner::Burn));
        assert_eq!(f, run(Learner::Fused));
        for (k, (x, y)) in f.iter().zip(&b).enumerate() {
            assert!((x - y).abs() <= 1e-3 * y.max(1e-3), "step {k}: {x} vs {y}");
        }
    }

    /// The global norm over all parameters is clipped, as torch's `clip_grad_norm_`: a loss
    /// scaled by 1000 gives gradients of norm ≫ 1, clipped to exactly ≈ 1.
    #[test]
    fn gradient_norm_is_clipped_globally() {
        let dev = Device::flex().autodiff();
        let net = with_burn_rng(&dev, 1, || ActorConfig::new(3, 2).with_hidden(8).init(&dev));
        let x = matrix(&[0.3, -0.1, 0.8, 0.2, 0.5, -0.7], 2, 3, &dev);
        let loss = net.forward(x).sum().mul_scalar(1000.0);
        let mut grads = GradientsParams::from_grads(loss.backward(), &net);
        let before = clip_grad_norm(&net, &mut grads, 1.0);
        assert!(before > 10.0, "{before}");
        let after = clip_grad_norm(&net, &mut grads, 1e9);
        assert!((after - 1.0).abs() < 1e-4, "clipped norm {after}");
        // The fused learner: the same rule on its flat gradient.
        let mut f = FusedActor::from_modules(&net, &net, AdamHyper::with_epsilon(1e-8)).unwrap();
        let obs = [0.3, -0.1, 0.8, 0.2, 0.5, -0.7];
        f.forward(Params::Online, &obs, 2);
        let fused_before = f.step_untargeted(&obs, &[1000.0; 4], 1e-4, Some(1.0));
        assert!((fused_before - before).abs() < 1e-4 * before, "{fused_before} vs {before}");
        let norm = f.grad().iter().map(|g| (*g as f64).powi(2)).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-4, "fused clipped norm {norm}");
    }

    #[test]
    fn mse_is_summed_over_dims_and_averaged_over_rows() {
        let (loss, g) = mse_grad(&[0.5, 0.0, 1.0, 1.0], &[0.0, 0.0, 0.0, 0.5], 2);
        assert!((loss - (0.25 + 1.0 + 0.25) / 2.0).abs() < 1e-12);
        assert_eq!(g, vec![0.5, 0.0, 1.0, 0.5]);
    }
}
