//! DGN's noise model `N(0, Σ_φ(s))`, `Σ_φ = L_φ L_φᵀ` (paper §3.2): the state-conditioned
//! covariance MLP (`LearnedCov`, `learned_cov.py`) and the paper's global, state-independent
//! ablation (`global_cov_mat`, §5.3).

use burn::config::Config;
use burn::module::{Module, Param};
use burn::nn::{Dropout, DropoutConfig, Initializer, Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

use super::torch_default_init;
use crate::mvn::{self, tril_dim, tril_len, MultivariateNormal};

/// A model of DGN's zero-mean exploration noise: raw Cholesky outputs per state.
pub trait NoiseCovariance {
    /// Action dimension `d`.
    fn action_dim(&self) -> usize;

    /// Raw outputs, `tril_indices` order (see [`mvn::scale_tril`]).
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]` → `[batch, d(d+1)/2]`
    fn raw(&self, obs: Tensor<2>) -> Tensor<2>;

    /// `L_φ(s)`: `[batch, obs_dim]` → `[batch, d, d]`.
    fn scale_tril(&self, obs: Tensor<2>) -> Tensor<3> {
        mvn::scale_tril(self.raw(obs))
    }

    /// `N(0, L_φ(s) L_φ(s)ᵀ)` for each state of the batch.
    fn noise_distribution(&self, obs: Tensor<2>) -> MultivariateNormal {
        MultivariateNormal::zero_mean_from_raw(self.raw(obs))
    }

    /// The DGN loss (paper eq. 2, minibatch mean): `−(1/b) Σₙ log N(δₙ; 0, Σ_φ(sₙ))`, with the
    /// regression targets `δ = a_demo − s.g.(π(s_demo))` already computed (and detached) by the
    /// caller.
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]`, `delta`: `[batch, d]` → `[1]`
    fn nll(&self, obs: Tensor<2>, delta: Tensor<2>) -> Tensor<1> {
        self.noise_distribution(obs).nll(delta)
    }
}

/// [`CovMlp`] hyper-parameters. Defaults are the official `LearnedCovExplorationConfig`'s
/// (`learned_cov.py:12-54`): 2 hidden layers of 128, dropout 0.5.
#[derive(Config, Debug, PartialEq)]
pub struct CovMlpConfig {
    /// State dimension (the same stacked state the actor sees).
    pub obs_dim: usize,
    /// Action dimension `d`; the net outputs `d(d+1)/2`.
    pub action_dim: usize,
    /// Width of every hidden layer (`hidden_size`).
    #[config(default = 128)]
    pub hidden: usize,
    /// Number of hidden `[Linear → ReLU → Dropout]` blocks (`n_layers`).
    #[config(default = 2)]
    pub num_layers: usize,
    /// Dropout after each hidden ReLU.
    #[config(default = 0.5)]
    pub dropout: f64,
    /// Weight and bias initialiser; default PyTorch's (`LazyLinear` = `nn.Linear` init).
    #[config(default = "torch_default_init()")]
    pub initializer: Initializer,
}

/// `[Linear(hidden) → ReLU → Dropout(p)] × num_layers → Linear(d(d+1)/2)` from the state, no
/// output activation (`make_mlp`, `explore_util.py:52-68`). Dropout comes *after* the ReLU here
/// (before it in the actor). The raw outputs become `L_φ(s)` through [`mvn::scale_tril`].
#[derive(Module, Debug)]
pub struct CovMlp {
    /// Hidden layers.
    pub hidden: Vec<Linear>,
    /// Shared by all hidden blocks (no parameters).
    pub dropout: Dropout,
    /// `hidden → d(d+1)/2`.
    pub head: Linear,
}

impl CovMlpConfig {
    /// Builds the net on `device`.
    pub fn init(&self, device: &Device) -> CovMlp {
        assert!(self.num_layers >= 1, "the covariance MLP needs at least one hidden layer");
        let linear =
            |i, o| LinearConfig::new(i, o).with_initializer(self.initializer.clone()).init(device);
        CovMlp {
            hidden: (0..self.num_layers)
                .map(|k| linear(if k == 0 { self.obs_dim } else { self.hidden }, self.hidden))
                .collect(),
            dropout: DropoutConfig::new(self.dropout).init(),
            head: linear(self.hidden, tril_len(self.action_dim)),
        }
    }

    /// Exact parameter count: `(obs+1)h + (L−1)(h+1)h + (h+1)·d(d+1)/2`.
    pub fn num_params(&self) -> usize {
        let (h, l) = (self.hidden, self.num_layers);
        (self.obs_dim + 1) * h + (l - 1) * (h + 1) * h + (h + 1) * tril_len(self.action_dim)
    }
}

impl CovMlp {
    /// Raw outputs `W_out · drop(relu(… drop(relu(W_1 s + b_1)) …)) + b_out`.
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]` → `[batch, d(d+1)/2]`
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<2> {
        let mut x = obs;
        for layer in &self.hidden {
            x = self.dropout.forward(relu(layer.forward(x)));
        }
        self.head.forward(x)
    }
}

impl NoiseCovariance for CovMlp {
    fn action_dim(&self) -> usize {
        let [_, m] = self.head.weight.dims();
        tril_dim(m).expect("head width is d(d+1)/2")
    }

    fn raw(&self, obs: Tensor<2>) -> Tensor<2> {
        self.forward(obs)
    }
}

/// [`GlobalCov`] hyper-parameters.
#[derive(Config, Debug, PartialEq)]
pub struct GlobalCovConfig {
    /// Action dimension `d`; the parameter has `d(d+1)/2` entries.
    pub action_dim: usize,
    /// Initialiser of the raw vector; `None` is the official `randn(d(d+1)/2) / √d`
    /// (`learned_cov.py:68-70`).
    pub initializer: Option<Initializer>,
}

/// The state-independent ablation: one learned raw vector `θ ∈ ℝ^{d(d+1)/2}`, `L = L(θ)` for every
/// state (`global_cov_mat=True`).
#[derive(Module, Debug)]
pub struct GlobalCov {
    /// `[d(d+1)/2]`, `tril_indices` order.
    pub raw: Param<Tensor<1>>,
}

impl GlobalCovConfig {
    /// Builds the parameter on `device`.
    pub fn init(&self, device: &Device) -> GlobalCov {
        let d = self.action_dim;
        let init = self
            .initializer
            .clone()
            .unwrap_or(Initializer::Normal { mean: 0.0, std: 1.0 / (d as f64).sqrt() });
        GlobalCov { raw: init.init([tril_len(d)], device) }
    }
}

impl NoiseCovariance for GlobalCov {
    fn action_dim(&self) -> usize {
        let [m] = self.raw.dims();
        tril_dim(m).expect("raw length is d(d+1)/2")
    }

    /// `θ` repeated for each row of `obs` (only its batch size is used).
    fn raw(&self, obs: Tensor<2>) -> Tensor<2> {
        let [b, _] = obs.dims();
        let [m] = self.raw.dims();
        self.raw.val().unsqueeze::<2>().expand([b, m])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mvn::reference;
    use burn::tensor::{Distribution, TensorData};

    fn dev() -> Device {
        Device::flex()
    }

    fn vec_of<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    /// obs 2 → 4 → 4 → 3 (d = 2) with all weights and biases 0.1, input [1, 1]:
    /// h₁ = 0.3, h₂ = 4·0.3·0.1 + 0.1 = 0.22, raw = 4·0.22·0.1 + 0.1 = 0.188 (each of 3 outputs);
    /// L = [[softplus(0.188) + 1e-5, 0], [0.188, softplus(0.188) + 1e-5]].
    #[test]
    fn exact_output_with_constant_weights() {
        let net = CovMlpConfig::new(2, 2)
            .with_hidden(4)
            .with_initializer(Initializer::Constant { value: 0.1 })
            .init(&dev());
        let raw = net.forward(Tensor::ones([1, 2], &dev()));
        assert_eq!(raw.dims(), [1, 3]);
        assert!(vec_of(raw).iter().all(|v| (*v - 0.188).abs() < 1e-6));
        let l = vec_of(net.scale_tril(Tensor::ones([1, 2], &dev())));
        let sp = reference::softplus(0.188) + 1e-5;
        for (g, w) in l.iter().zip([sp, 0.0, 0.188, sp]) {
            assert!((*g as f64 - w).abs() < 1e-6, "{g} vs {w}");
        }
        assert_eq!(net.action_dim(), 2);
    }

    /// Batched states with d = 7 give 28 raw outputs and 7×7 factors.
    #[test]
    fn shapes_d7() {
        let net = CovMlpConfig::new(57, 7).init(&dev());
        let obs = Tensor::<2>::random([9, 57], Distribution::Normal(0.0, 1.0), &dev());
        assert_eq!(net.forward(obs.clone()).dims(), [9, 28]);
        assert_eq!(net.scale_tril(obs.clone()).dims(), [9, 7, 7]);
        let dist = net.noise_distribution(obs.clone());
        assert_eq!(dist.sample().dims(), [9, 7]);
        assert_eq!(net.nll(obs, Tensor::zeros([9, 7], &dev())).dims(), [1]);
    }

    #[test]
    fn param_count_and_display() {
        let cfg = CovMlpConfig::new(57, 7);
        // (57+1)·128 + (128+1)·128 + (128+1)·28
        assert_eq!(cfg.num_params(), 27_548);
        let net = cfg.init(&dev());
        assert_eq!(net.num_params(), 27_548);
        let small = CovMlpConfig::new(3, 2).with_hidden(4).init(&dev());
        let want = "\
CovMlp {
  hidden: Vec<0..2> {
    0: Linear {d_input: 3, d_output: 4, bias: true, params: 16}
    1: Linear {d_input: 4, d_output: 4, bias: true, params: 20}
  }
  dropout: Dropout {prob: 0.5}
  head: Linear {d_input: 4, d_output: 3, bias: true, params: 15}
  params: 51
}";
        assert_eq!(format!("{small}"), want);
        let global = GlobalCovConfig::new(7).init(&dev());
        assert_eq!(global.num_params(), 28);
        assert_eq!(global.action_dim(), 7);
    }

    /// The global variant ignores the state: every row gets the same `L(θ)`.
    #[test]
    fn global_cov_is_state_independent() {
        let raw: Vec<f32> = (0..6).map(|k| k as f32 * 0.3 - 0.7).collect();
        let global = GlobalCov {
            raw: Param::from_tensor(Tensor::from_data(TensorData::new(raw.clone(), [6]), &dev())),
        };
        let obs = Tensor::<2>::random([3, 11], Distribution::Normal(0.0, 5.0), &dev());
        let l = vec_of(global.scale_tril(obs));
        let want = reference::scale_tril(&raw.iter().map(|&v| v as f64).collect::<Vec<_>>());
        for row in 0..3 {
            for (g, w) in l[row * 9..][..9].iter().zip(&want) {
                assert!((*g as f64 - w).abs() < 1e-6, "{g} vs {w}");
            }
        }
    }

    /// Official init `randn(m)/√d`: the sample std of 28 draws is near 1/√7 (loose: 28 draws).
    #[test]
    fn global_cov_default_init_scale() {
        let d = dev();
        d.seed(11);
        let global = GlobalCovConfig::new(7).init(&d);
        let v = vec_of(global.raw.val());
        let sd = (v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>() / 28.0).sqrt();
        assert!((0.2..0.6).contains(&sd), "{sd}");
    }

    fn adam_fit<M: Module + NoiseCovariance>(
        mut net: M,
        obs: Tensor<2>,
        delta: Tensor<2>,
        steps: usize,
        lr: f64,
    ) -> M {
        use burn::optim::{AdamConfig, GradientsParams};
        let mut opt = AdamConfig::new().init();
        for _ in 0..steps {
            let loss = net.nll(obs.clone(), delta.clone());
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = opt.step(lr, net, grads);
        }
        net
    }

    /// Fitting the global covariance by Adam on the NLL recovers the data's (zero-mean, 1/n)
    /// second-moment matrix: the DGN fit end to end (nets + mvn + burn autodiff + optimiser).
    #[test]
    fn global_cov_fit_recovers_the_sample_covariance() {
        use rand::{rngs::StdRng, SeedableRng};
        use rand_distr::{Distribution as _, StandardNormal};
        let ad = dev().autodiff();
        ad.seed(1);
        let (n, l_true) = (400, [[0.5, 0.0], [-0.4, 0.2]]);
        let mut rng = StdRng::seed_from_u64(3);
        let mut x = Vec::with_capacity(2 * n);
        for _ in 0..n {
            let z: [f64; 2] = [StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng)];
            x.push((l_true[0][0] * z[0]) as f32);
            x.push((l_true[1][0] * z[0] + l_true[1][1] * z[1]) as f32);
        }
        let s: Vec<f64> = (0..4)
            .map(|ij| {
                (0..n).map(|k| x[2 * k + ij / 2] as f64 * x[2 * k + ij % 2] as f64).sum::<f64>()
                    / n as f64
            })
            .collect();
        let delta = Tensor::<2>::from_data(TensorData::new(x, [n, 2]), &ad);
        let obs = Tensor::<2>::zeros([n, 1], &ad);
        let fitted = adam_fit(GlobalCovConfig::new(2).init(&ad), obs.clone(), delta, 600, 0.05);
        let cov =
            vec_of(fitted.valid().noise_distribution(obs.valid().slice([0..1, 0..1])).covariance());
        for (c, s) in cov.iter().zip(&s) {
            assert!((*c as f64 - s).abs() <= 1e-3, "fitted {cov:?} vs sample {s:?}");
        }
    }

    /// The state-conditioned net learns a state-dependent scale: δ ~ N(0, 0.1²I) where s = −1
    /// and N(0, I) where s = +1 (the point of DGN's `Σ_φ(s)`, paper §3.2).
    #[test]
    fn cov_mlp_learns_state_dependent_noise() {
        let ad = dev().autodiff();
        ad.seed(2);
        let n = 512;
        let s: Vec<f32> = (0..n).map(|k| if k % 2 == 0 { -1.0 } else { 1.0 }).collect();
        let obs = Tensor::<2>::from_data(TensorData::new(s.clone(), [n, 1]), &ad);
        let z = Tensor::<2>::random([n, 2], Distribution::Normal(0.0, 1.0), &ad);
        let scale = obs.clone().add_scalar(1.0).mul_scalar(0.45).add_scalar(0.1); // 0.1 or 1.0
        let delta = z * scale;
        let net = CovMlpConfig::new(1, 2).with_hidden(32).with_dropout(0.0).init(&ad);
        let net = adam_fit(net, obs, delta, 400, 1e-2).valid();
        let probe = Tensor::<2>::from_data([[-1.0], [1.0]], &dev());
        let cov = vec_of(net.noise_distribution(probe).covariance());
        let (lo, hi) = (cov[0].sqrt(), cov[4].sqrt());
        assert!(
            (0.07..0.14).contains(&lo) && (0.8..1.25).contains(&hi),
            "std at s=−1: {lo}, s=+1: {hi}"
        );
    }

    /// Gradients of the DGN NLL reach the covariance MLP's first layer and the global vector.
    #[test]
    fn nll_gradients_flow_to_parameters() {
        let ad = dev().autodiff();
        let net = CovMlpConfig::new(5, 3).with_dropout(0.0).init(&ad);
        let obs = Tensor::<2>::random([6, 5], Distribution::Normal(0.0, 1.0), &ad);
        let delta = Tensor::<2>::random([6, 3], Distribution::Normal(0.0, 0.3), &ad);
        let grads = net.nll(obs.clone(), delta.clone()).backward();
        assert!(net.hidden[0].weight.grad(&grads).is_some());
        let global = GlobalCovConfig::new(3).init(&ad);
        let grads = global.nll(obs, delta).backward();
        let g = vec_of(global.raw.grad(&grads).expect("global grad"));
        assert_eq!(g.len(), 6);
        assert!(g.iter().all(|v| v.is_finite()) && g.iter().any(|v| *v != 0.0));
    }
}
