//! IQL's stochastic actor (`IQLFcActor`, `rl/iql_agent.py:435-495`): a diagonal
//! Gaussian around a tanh mean with a learned, clamped log-std.

use burn::config::Config;
use burn::module::Module;
use burn::nn::{Initializer, Linear, LinearConfig};
use burn::tensor::activation::{relu, tanh};
use burn::tensor::{Device, Tensor};

use super::torch_default_init;

/// `½ ln 2π`.
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// [`GaussianActor`] hyper-parameters. Defaults are the official `IQLFcActor`'s: 3 hidden layers
/// of 1024, no LayerNorm, dropout 0, log-std clamped to `[-20, 2]`.
#[derive(Config, Debug, PartialEq)]
pub struct GaussianActorConfig {
    /// State dimension.
    pub obs_dim: usize,
    /// Action dimension.
    pub action_dim: usize,
    /// Width of every hidden layer.
    #[config(default = 1024)]
    pub hidden: usize,
    /// Number of hidden `[Linear → ReLU]` blocks.
    #[config(default = 3)]
    pub num_layers: usize,
    /// Lower clamp of the log-std head.
    #[config(default = -20.0)]
    pub log_std_min: f64,
    /// Upper clamp of the log-std head.
    #[config(default = 2.0)]
    pub log_std_max: f64,
    /// Weight and bias initialiser; the default is PyTorch's `nn.Linear` init.
    #[config(default = "torch_default_init()")]
    pub initializer: Initializer,
}

/// `π(·|s) = N(tanh(W_μ h(s) + b_μ), diag(exp(2·clamp(W_σ h(s) + b_σ))))` with the trunk
/// `h(s) = relu(W_L … relu(W_1 s + b_1) …)`.
///
/// The official distribution is a `TruncatedMultivariateNormal` (`ibrl_utils.py:149-177`) whose
/// samples are clamped to ±(1−1e-6) but whose `log_prob` is the untruncated Gaussian density:
/// [`log_prob`](Self::log_prob) reproduces that (no tanh Jacobian, no truncation mass).
#[derive(Module, Debug)]
pub struct GaussianActor {
    /// The hidden Linear layers, `obs_dim → hidden → … → hidden`.
    pub hidden: Vec<Linear>,
    /// `hidden → action_dim`, followed by tanh.
    pub mean: Linear,
    /// `hidden → action_dim`, clamped to `[log_std_min, log_std_max]`.
    pub log_std: Linear,
    #[module(skip)]
    /// Lower clamp of the log-std.
    pub log_std_min: f64,
    #[module(skip)]
    /// Upper clamp of the log-std.
    pub log_std_max: f64,
}

impl GaussianActorConfig {
    /// Builds the actor on `device` (use an autodiff device to train it).
    pub fn init(&self, device: &Device) -> GaussianActor {
        assert!(self.num_layers >= 1, "the actor needs at least one hidden layer");
        assert!(self.log_std_min <= self.log_std_max, "log-std clamp range");
        let linear =
            |i, o| LinearConfig::new(i, o).with_initializer(self.initializer.clone()).init(device);
        GaussianActor {
            hidden: (0..self.num_layers)
                .map(|k| linear(if k == 0 { self.obs_dim } else { self.hidden }, self.hidden))
                .collect(),
            mean: linear(self.hidden, self.action_dim),
            log_std: linear(self.hidden, self.action_dim),
            log_std_min: self.log_std_min,
            log_std_max: self.log_std_max,
        }
    }

    /// Exact parameter count: `(obs+1)h + (L−1)(h+1)h + 2(h+1)a`.
    pub fn num_params(&self) -> usize {
        let (h, l) = (self.hidden, self.num_layers);
        (self.obs_dim + 1) * h + (l - 1) * (h + 1) * h + 2 * (h + 1) * self.action_dim
    }
}

impl GaussianActor {
    /// The mean `tanh(…)` and the clamped log-std.
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]`
    /// - output: `([batch, action_dim], [batch, action_dim])`
    pub fn forward(&self, obs: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let mut x = obs;
        for layer in &self.hidden {
            x = relu(layer.forward(x));
        }
        let mean = tanh(self.mean.forward(x.clone()));
        let log_std = self.log_std.forward(x).clamp(self.log_std_min, self.log_std_max);
        (mean, log_std)
    }

    /// `log π(a|s) = Σ_d [−(a_d−μ_d)²/(2σ_d²) − log σ_d − ½ log 2π]`.
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]`, `actions`: `[batch, action_dim]`
    /// - output: `[batch]`
    pub fn log_prob(&self, obs: Tensor<2>, actions: Tensor<2>) -> Tensor<1> {
        let (mean, log_std) = self.forward(obs);
        let [b, d] = mean.dims();
        let z = (actions - mean) * log_std.clone().neg().exp();
        let per_dim = z.square().mul_scalar(-0.5) - log_std;
        per_dim.sum_dim(1).reshape([b]).sub_scalar(d as f64 * HALF_LN_2PI)
    }

    /// `(obs_dim, action_dim)`.
    pub fn dims(&self) -> (usize, usize) {
        let [obs, _] = self.hidden[0].weight.dims();
        let [_, act] = self.mean.weight.dims();
        (obs, act)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensors::{host, matrix};

    fn dev() -> Device {
        Device::flex()
    }

    fn constant(c: f64) -> Initializer {
        Initializer::Constant { value: c }
    }

    /// obs 2 → 3 → 3 → (mean 1, log-std 1), every weight and bias 0.1:
    /// `[1, 1]`: h₁ = 2·0.1 + 0.1 = 0.3, h₂ = 3·0.3·0.1 + 0.1 = 0.19, head = 3·0.19·0.1 + 0.1 =
    /// 0.157 → mean tanh(0.157), log-std 0.157;
    /// `[−1, −1]`: h₁ = relu(−0.1) = 0, h₂ = 0.1, head = 0.13 → mean tanh(0.13), log-std 0.13.
    #[test]
    fn exact_output_with_constant_weights() {
        let actor = GaussianActorConfig::new(2, 1)
            .with_hidden(3)
            .with_num_layers(2)
            .with_initializer(constant(0.1))
            .init(&dev());
        let x = Tensor::<2>::from_data([[1.0, 1.0], [-1.0, -1.0]], &dev());
        let (mean, log_std) = actor.forward(x);
        let (mean, log_std) = (host(mean), host(log_std));
        for (k, head) in [0.157f64, 0.13].into_iter().enumerate() {
            assert!((mean[k] as f64 - head.tanh()).abs() < 1e-6, "{} vs {}", mean[k], head.tanh());
            assert!((log_std[k] as f64 - head).abs() < 1e-6, "{} vs {head}", log_std[k]);
        }
        assert_eq!(actor.dims(), (2, 1));
    }

    /// Against the f64 density on random nets, states and actions (some far from the mean).
    #[test]
    fn log_prob_matches_the_f64_formula() {
        let d = dev();
        d.seed(4);
        let actor = GaussianActorConfig::new(4, 3).with_hidden(16).init(&d);
        let obs: Vec<f32> = (0..20).map(|k| ((k * 7 % 11) as f32 - 5.0) * 0.3).collect();
        let act: Vec<f32> = (0..15).map(|k| ((k * 5 % 13) as f32 - 6.0) * 0.25).collect();
        let lp = host(actor.log_prob(matrix(&obs, 5, 4, &d), matrix(&act, 5, 3, &d)));
        let (mean, log_std) = actor.forward(matrix(&obs, 5, 4, &d));
        let (mean, log_std) = (host(mean), host(log_std));
        for (i, got) in lp.iter().enumerate() {
            let want: f64 = (0..3)
                .map(|j| {
                    let (a, m, s) =
                        (act[i * 3 + j] as f64, mean[i * 3 + j] as f64, log_std[i * 3 + j] as f64);
                    let var = (2.0 * s).exp();
                    -(a - m).powi(2) / (2.0 * var) - s - 0.5 * (2.0 * std::f64::consts::PI).ln()
                })
                .sum();
            assert!((*got as f64 - want).abs() <= 1e-5 * want.abs().max(1.0), "{got} vs {want}");
        }
    }

    /// Large head outputs of either sign stop at `[log_std_min, log_std_max]`.
    #[test]
    fn log_std_is_clamped() {
        let d = dev();
        let cfg = GaussianActorConfig::new(2, 2).with_hidden(4).with_initializer(constant(1.0));
        let mut actor = cfg.init(&d);
        let obs = Tensor::<2>::ones([1, 2], &d).mul_scalar(10.0);
        assert_eq!(host(actor.forward(obs.clone()).1), vec![2.0, 2.0]);
        actor.log_std = LinearConfig::new(4, 2).with_initializer(constant(-1.0)).init(&d);
        assert_eq!(host(actor.forward(obs.clone()).1), vec![-20.0, -20.0]);
        let narrow = cfg.with_log_std_min(-1.5).with_log_std_max(0.5).init(&d);
        assert_eq!(host(narrow.forward(obs).1), vec![0.5, 0.5]);
    }

    #[test]
    fn param_count() {
        let cfg = GaussianActorConfig::new(57, 7);
        // (57+1)·1024 + 2·(1024+1)·1024 + 2·(1024+1)·7
        assert_eq!(cfg.num_params(), 2_172_942);
        assert_eq!(cfg.init(&dev()).num_params(), 2_172_942);
    }
}
