//! Data-Guided Noise (paper §3; `LearnedCov`, `rl/exploration/learned_cov.py`).
//!
//! * **Eq. 2, the fit** ([`DataGuidedNoise::refit`]): every `update_every = 1000` env steps,
//!   starting at step 0, `φ` minimises
//!   `L_DGN = −(1/b) Σ log N(a*ₜ − s.g.(π_θ(sₜ)); 0, Σ_φ(sₜ))` over the (state, expert action)
//!   pairs of the **full** first-N demos, with `π_θ` the online actor's deterministic output
//!   (post-tanh, no dropout). AdamW (lr 3e-4, weight decay 3e-2), batch 128, 2 epochs per refit,
//!   warm-started across refits, dropout on while fitting (`learned_cov.py:221-297`).
//! * **Eq. 3, the noise** ([`DataGuidedNoise::sample`]): `ε = L_φ(s) z`, `z ~ N(0, I)`, with the
//!   net in eval mode; `Σ_φ = L_φ L_φᵀ` comes from [`crate::mvn::scale_tril`].
//! * **§3.4, the shut-off** ([`ShutOff`]): while ≥ 50 % of the last 10 training episodes
//!   succeeded, the noise is `0.1 · N(0, I)` instead; it comes back when the rate drops
//!   (`lc_stay_shutoff = False`, `learned_cov.py:169-218, 306-318`).
//!
//! Where we differ on purpose: the released code crashes at its first refit on an undefined
//! `use_cor_noise` field (`learned_cov.py:223-226`); the colored-noise buffer it would build is
//! never read, so we implement the intended `use_cor_noise = False` behaviour.

use std::collections::VecDeque;

use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use rand::seq::SliceRandom;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::nets::{Actor, CovMlp, CovMlpConfig, GlobalCov, GlobalCovConfig, NoiseCovariance};
use crate::rng::fill_normal;
use crate::tensors::{host, matrix, scalar};
use crate::trajectory::Trajectory;

/// Every DGN hyper-parameter with the official default (`LearnedCovExplorationConfig`,
/// `learned_cov.py:12-54`; the network sizes live in [`CovMlpConfig`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DgnConfig {
    /// Refit period in env steps (`update_freq`).
    pub update_every: u64,
    /// AdamW learning rate.
    pub lr: f64,
    /// AdamW weight decay (applies to every parameter, biases included, as in torch).
    pub weight_decay: f64,
    /// AdamW ε (torch's default).
    pub adam_eps: f64,
    /// NLL minibatch (the last, smaller batch of an epoch is kept: `drop_last=False`).
    pub batch_size: usize,
    /// Epochs over all demo pairs per refit (`eps_per_update`).
    pub epochs: usize,
    /// The paper's §5.3 ablation: one state-independent Cholesky factor (`global_cov_mat`).
    pub global: bool,
    /// Success fraction of the last `shutoff_window` training episodes at which DGN shuts off
    /// (`lc_shutoff_frac`; compared as `rate > frac − 1e-4`). Negative disables the shut-off.
    pub shutoff_frac: f64,
    /// Episodes in the shut-off window (`lc_shutoff_trigger_num_eps`).
    pub shutoff_window: usize,
    /// Once off, stay off (`lc_stay_shutoff`).
    pub stay_shutoff: bool,
    /// Isotropic std used while shut off (`post_lc_std`).
    pub post_shutoff_std: f64,
}

impl Default for DgnConfig {
    fn default() -> Self {
        Self {
            update_every: 1000,
            lr: 3e-4,
            weight_decay: 3e-2,
            adam_eps: 1e-8,
            batch_size: 128,
            epochs: 2,
            global: false,
            shutoff_frac: 0.5,
            shutoff_window: 10,
            stay_shutoff: false,
            post_shutoff_std: 0.1,
        }
    }
}

/// The shut-off rule of §3.4 over the last `window` training (exploration) episodes. Fewer than
/// `window` finished episodes count as rate 0 (`learned_cov.py:313-318`); warm-up and evaluation
/// episodes are not recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShutOff {
    frac: f64,
    window: usize,
    stay: bool,
    recent: VecDeque<bool>,
    latched: bool,
}

impl ShutOff {
    /// An empty window.
    pub fn new(cfg: &DgnConfig) -> Self {
        Self {
            frac: cfg.shutoff_frac,
            window: cfg.shutoff_window,
            stay: cfg.stay_shutoff,
            recent: VecDeque::new(),
            latched: false,
        }
    }

    /// Records a finished training episode.
    pub fn record(&mut self, success: bool) {
        self.recent.push_back(success);
        while self.recent.len() > self.window {
            self.recent.pop_front();
        }
        if self.stay && self.rate_reached() {
            self.latched = true;
        }
    }

    /// Success rate of the window (0 until it is full).
    pub fn rate(&self) -> f64 {
        if self.recent.len() < self.window || self.window == 0 {
            return 0.0;
        }
        self.recent.iter().filter(|s| **s).count() as f64 / self.window as f64
    }

    fn rate_reached(&self) -> bool {
        self.frac >= 0.0 && self.rate() > self.frac - 1e-4
    }

    /// DGN is currently replaced by isotropic noise.
    pub fn is_off(&self) -> bool {
        self.latched || self.rate_reached()
    }
}

/// The covariance model: the paper's state-conditioned MLP or its global ablation.
#[derive(Module, Debug)]
pub enum CovNet {
    /// The state-conditioned MLP (the paper's).
    Mlp(CovMlp),
    /// The state-independent ablation.
    Global(GlobalCov),
}

impl NoiseCovariance for CovNet {
    fn action_dim(&self) -> usize {
        match self {
            CovNet::Mlp(m) => m.action_dim(),
            CovNet::Global(g) => g.action_dim(),
        }
    }

    fn raw(&self, obs: Tensor<2>) -> Tensor<2> {
        match self {
            CovNet::Mlp(m) => m.raw(obs),
            CovNet::Global(g) => g.raw(obs),
        }
    }
}

/// What one refit did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RefitStats {
    /// Mean minibatch NLL of the first and of the last epoch.
    pub nll_first_epoch: f64,
    /// The mean NLL of the last epoch.
    pub nll_last_epoch: f64,
    /// Mean of `diag Σ_φ(s)` over the demo states after the refit.
    pub sigma_diag_mean: f64,
    /// `‖δ‖²` averaged over the demo pairs: how far the actor is from the expert.
    pub delta_sq_mean: f64,
    /// Gradient steps of the fit.
    pub gradient_steps: usize,
}

/// The learned noise model with its optimiser and the demo (state, action) pairs it fits.
pub struct DataGuidedNoise {
    /// The settings.
    pub cfg: DgnConfig,
    /// The covariance net.
    pub net: CovNet,
    /// Its optimiser.
    pub opt: ModuleOptimizer,
    eval_net: CovNet,
    device: Device,
    plain: Device,
    obs_dim: usize,
    action_dim: usize,
    demo_obs: Vec<f32>,
    demo_actions: Vec<f32>,
    pairs: usize,
}

impl DataGuidedNoise {
    /// The model for `demos` (every timestep of each is a fitting pair). The device's RNG
    /// initialises the net.
    pub fn new(
        cfg: DgnConfig,
        mlp: &CovMlpConfig,
        global: &GlobalCovConfig,
        demos: &[Trajectory],
        device: &Device,
    ) -> Self {
        let device = if device.is_autodiff() { device.clone() } else { device.clone().autodiff() };
        let net = if cfg.global {
            CovNet::Global(global.init(&device))
        } else {
            CovNet::Mlp(mlp.init(&device))
        };
        Self::with_net(cfg, net, mlp.obs_dim, demos, &device)
    }

    /// Around a given net (checkpoint load).
    pub fn with_net(
        cfg: DgnConfig,
        net: CovNet,
        obs_dim: usize,
        demos: &[Trajectory],
        device: &Device,
    ) -> Self {
        let action_dim = net.action_dim();
        let mut demo_obs = Vec::new();
        let mut demo_actions = Vec::new();
        for d in demos {
            assert_eq!((d.obs_dim, d.action_dim), (obs_dim, action_dim), "demo dimensions");
            demo_obs.extend_from_slice(&d.obs);
            demo_actions.extend_from_slice(&d.actions);
        }
        let pairs = demo_actions.len() / action_dim.max(1);
        let opt = AdamWConfig::new()
            .with_weight_decay(cfg.weight_decay as f32)
            .with_epsilon(cfg.adam_eps as f32)
            .init();
        Self {
            eval_net: net.valid(),
            net,
            opt,
            cfg,
            plain: device.clone().inner(),
            device: device.clone(),
            obs_dim,
            action_dim,
            demo_obs,
            demo_actions,
            pairs,
        }
    }

    /// The autodiff device the net trains on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Number of (state, expert action) pairs.
    pub fn pairs(&self) -> usize {
        self.pairs
    }

    /// `δ = a* − μ(s)` for every demo pair, with the deterministic actor (`explore_util.py:8-49`).
    pub fn deltas(&self, actor: &Actor) -> Vec<f32> {
        const CHUNK: usize = 1024;
        let mut out = Vec::with_capacity(self.demo_actions.len());
        for start in (0..self.pairs).step_by(CHUNK) {
            let rows = CHUNK.min(self.pairs - start);
            let s = &self.demo_obs[start * self.obs_dim..(start + rows) * self.obs_dim];
            let mu = host(actor.forward(matrix(s, rows, self.obs_dim, &self.plain)));
            let a = &self.demo_actions[start * self.action_dim..(start + rows) * self.action_dim];
            out.extend(a.iter().zip(&mu).map(|(a, m)| a - m));
        }
        out
    }

    /// Eq. 2: `epochs` passes of shuffled minibatches over the demo pairs against the current
    /// actor. `rng` shuffles; dropout draws from the device RNG, which the caller seeds.
    pub fn refit(&mut self, actor: &Actor, rng: &mut impl Rng) -> RefitStats {
        let deltas = self.deltas(actor);
        let mut stats = RefitStats {
            delta_sq_mean: deltas.iter().map(|d| (d * d) as f64).sum::<f64>() / self.pairs as f64,
            ..Default::default()
        };
        let (od, ad, bs) = (self.obs_dim, self.action_dim, self.cfg.batch_size);
        let mut order: Vec<usize> = (0..self.pairs).collect();
        let (mut s, mut d) = (Vec::with_capacity(bs * od), Vec::with_capacity(bs * ad));
        for epoch in 0..self.cfg.epochs {
            order.shuffle(rng);
            let (mut sum, mut count) = (0.0, 0usize);
            for chunk in order.chunks(bs) {
                s.clear();
                d.clear();
                for &i in chunk {
                    s.extend_from_slice(&self.demo_obs[i * od..(i + 1) * od]);
                    d.extend_from_slice(&deltas[i * ad..(i + 1) * ad]);
                }
                let rows = chunk.len();
                let loss = self
                    .net
                    .nll(matrix(&s, rows, od, &self.device), matrix(&d, rows, ad, &self.device));
                sum += scalar(loss.clone().detach());
                count += 1;
                let grads = GradientsParams::from_grads(loss.backward(), &self.net);
                let net = std::mem::replace(&mut self.net, self.eval_net.clone());
                self.net = self.opt.step(self.cfg.lr, net, grads);
                stats.gradient_steps += 1;
            }
            let mean = sum / count.max(1) as f64;
            if epoch == 0 {
                stats.nll_first_epoch = mean;
            }
            stats.nll_last_epoch = mean;
        }
        self.eval_net = self.net.valid();
        stats.sigma_diag_mean = self.sigma_diag_mean();
        stats
    }

    /// Mean of `diag Σ_φ(s) = Σ_j L_ij²` over the demo states.
    pub fn sigma_diag_mean(&self) -> f64 {
        if self.pairs == 0 {
            return 0.0;
        }
        let l =
            self.eval_net.scale_tril(matrix(&self.demo_obs, self.pairs, self.obs_dim, &self.plain));
        let diag_sigma = l.square().sum_dim(2); // [n, d, 1]: Σ_j L_ij² = Σ_ii
        scalar(diag_sigma.mean().reshape([1]))
    }

    /// Eq. 3's `ε ~ N(0, L_φ(s) L_φ(s)ᵀ)` for one state: `ε = L z`.
    pub fn sample(&self, obs: &[f32], rng: &mut impl Rng) -> Vec<f32> {
        let l = host(self.eval_net.scale_tril(matrix(obs, 1, self.obs_dim, &self.plain)));
        let d = self.action_dim;
        let mut z = vec![0f32; d];
        fill_normal(rng, &mut z);
        (0..d).map(|i| (0..=i).map(|j| l[i * d + j] * z[j]).sum()).collect()
    }

    /// `L_φ(s)` for a batch of host states (for analysis and tests), `[rows, d, d]` row-major.
    pub fn scale_tril(&self, obs: &[f32], rows: usize) -> Vec<f32> {
        host(self.eval_net.scale_tril(matrix(obs, rows, self.obs_dim, &self.plain)))
    }

    /// Rebuilds the eval copy after the net was replaced.
    pub fn refresh_eval(&mut self) {
        self.eval_net = self.net.valid();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::ActorConfig;
    use crate::rng::{stream_rng, with_burn_rng, Stream};
    use rand::RngExt;

    /// Demos whose expert actions are `μ(s) + ε`, with `ε` broad along action 0 in one half of the
    /// state space and along action 1 in the other: what eq. 2 must learn is a state-conditioned
    /// covariance.
    fn setup(global: bool, lr: f64) -> (DataGuidedNoise, Actor, Vec<f32>, Vec<f32>) {
        let dev = Device::flex();
        let actor = with_burn_rng(&dev, 1, || ActorConfig::new(3, 2).with_hidden(8).init(&dev));
        let mut rng = stream_rng(0, Stream::Refit, 99);
        let mut demos = Vec::new();
        let (mut a_states, mut b_states) = (Vec::new(), Vec::new());
        for k in 0..40 {
            let side = if k % 2 == 0 { 1.0f32 } else { -1.0 };
            let mut t = Trajectory::new(3, 2);
            for _ in 0..50 {
                let s = [side, rng.random_range(-0.2f32..0.2), rng.random_range(-0.2f32..0.2)];
                let mu = host(actor.forward(matrix(&s, 1, 3, &dev)));
                let mut z = [0f32; 2];
                fill_normal(&mut rng, &mut z);
                let (s0, s1) = if side > 0.0 { (0.4, 0.05) } else { (0.05, 0.4) };
                t.push(&s, &[mu[0] + s0 * z[0], mu[1] + s1 * z[1]], 0.0);
                if side > 0.0 {
                    a_states.extend_from_slice(&s)
                } else {
                    b_states.extend_from_slice(&s)
                }
            }
            demos.push(t);
        }
        let cfg = DgnConfig { lr, global, weight_decay: 0.0, ..Default::default() };
        let dgn = with_burn_rng(&dev, 2, || {
            DataGuidedNoise::new(
                cfg,
                &CovMlpConfig::new(3, 2),
                &GlobalCovConfig::new(2),
                &demos,
                &dev,
            )
        });
        (dgn, actor, a_states, b_states)
    }

    fn mean_sigma(dgn: &DataGuidedNoise, states: &[f32]) -> [f64; 2] {
        let n = states.len() / 3;
        let l = dgn.scale_tril(states, n);
        let mut out = [0.0; 2];
        for k in 0..n {
            let m = &l[k * 4..k * 4 + 4]; // [[l00, 0], [l10, l11]]
            out[0] += (m[0] * m[0]) as f64 / n as f64;
            out[1] += (m[2] * m[2] + m[3] * m[3]) as f64 / n as f64;
        }
        out
    }

    #[test]
    fn refits_learn_a_state_conditioned_covariance() {
        let (mut dgn, actor, a, b) = setup(false, 3e-3);
        assert_eq!(dgn.pairs(), 2000);
        let mut rng = stream_rng(0, Stream::Refit, 0);
        let first = with_burn_rng(&Device::flex(), 3, || dgn.refit(&actor, &mut rng));
        // 2 epochs of ceil(2000/128) = 16 minibatches (the last one partial).
        assert_eq!(first.gradient_steps, 32);
        let mut last = first;
        for k in 1..40 {
            last = with_burn_rng(&Device::flex(), 3 + k, || dgn.refit(&actor, &mut rng));
        }
        assert!(last.nll_last_epoch < first.nll_first_epoch - 1.0, "{first:?} → {last:?}");
        let (sa, sb) = (mean_sigma(&dgn, &a), mean_sigma(&dgn, &b));
        // Truth: Σ_A = diag(0.16, 0.0025), Σ_B = diag(0.0025, 0.16).
        assert!(sa[0] > 4.0 * sa[1], "side A: {sa:?}");
        assert!(sb[1] > 4.0 * sb[0], "side B: {sb:?}");
        assert!((sa[0] - 0.16).abs() < 0.06 && (sb[1] - 0.16).abs() < 0.06, "{sa:?} {sb:?}");
        // δ is a* − μ(s): ‖δ‖² averages 0.16 + 0.0025.
        assert!((last.delta_sq_mean - 0.1625).abs() < 0.02, "{}", last.delta_sq_mean);
    }

    /// The global ablation cannot tell the halves apart: it fits the pooled covariance
    /// `diag(0.08125, 0.08125)`.
    #[test]
    fn the_global_ablation_fits_the_pooled_covariance() {
        let (mut dgn, actor, a, b) = setup(true, 1e-2);
        let mut rng = stream_rng(0, Stream::Refit, 0);
        for k in 0..60 {
            with_burn_rng(&Device::flex(), k, || dgn.refit(&actor, &mut rng));
        }
        let (sa, sb) = (mean_sigma(&dgn, &a), mean_sigma(&dgn, &b));
        assert_eq!(sa, sb);
        for v in sa {
            assert!((v - 0.08125).abs() < 0.015, "{sa:?}");
        }
    }

    #[test]
    fn samples_follow_the_fitted_factor() {
        let (dgn, _, a, _) = setup(false, 3e-3);
        let s = &a[..3];
        let l = dgn.scale_tril(s, 1);
        let mut rng = stream_rng(0, Stream::Exploration, 0);
        let n = 20_000;
        let mut cov = [0f64; 3];
        for _ in 0..n {
            let e = dgn.sample(s, &mut rng);
            cov[0] += (e[0] * e[0]) as f64 / n as f64;
            cov[1] += (e[0] * e[1]) as f64 / n as f64;
            cov[2] += (e[1] * e[1]) as f64 / n as f64;
        }
        let want = [l[0] * l[0], l[0] * l[2], l[2] * l[2] + l[3] * l[3]].map(|v| v as f64);
        // Var of a sample second moment ≈ 2σ⁴/n: 6 standard errors.
        for (g, w) in cov.iter().zip(want) {
            let se = (2.0 * want[0].max(want[2]).powi(2) / n as f64).sqrt();
            assert!((g - w).abs() < 6.0 * se, "{cov:?} vs {want:?}");
        }
    }

    /// ≥ 5 of the last 10 training episodes switch DGN off; dropping below switches it back on.
    #[test]
    fn shut_off_hysteresis_over_the_last_ten_episodes() {
        let mut s = ShutOff::new(&DgnConfig::default());
        for _ in 0..9 {
            s.record(true);
        }
        assert!(!s.is_off(), "fewer than 10 episodes count as rate 0");
        s.record(false);
        assert!(s.is_off()); // 9/10
        for _ in 0..4 {
            s.record(false);
        }
        assert!(s.is_off(), "5/10 is still ≥ 0.5");
        assert_eq!(s.rate(), 0.5);
        s.record(false);
        assert!(!s.is_off(), "4/10 brings DGN back");
        let mut stay = ShutOff::new(&DgnConfig { stay_shutoff: true, ..Default::default() });
        (0..10).for_each(|_| stay.record(true));
        (0..10).for_each(|_| stay.record(false));
        assert!(stay.is_off(), "lc_stay_shutoff latches");
        let mut never = ShutOff::new(&DgnConfig { shutoff_frac: -1.0, ..Default::default() });
        (0..10).for_each(|_| never.record(true));
        assert!(!never.is_off());
    }
}
