//! The deterministic TD3 actor and the BC policy (same shape) of the official code.

use burn::config::Config;
use burn::module::Module;
use burn::nn::{Dropout, DropoutConfig, Initializer, Linear, LinearConfig};
use burn::tensor::activation::{relu, tanh};
use burn::tensor::{Device, Tensor};

use super::torch_default_init;

/// [`Actor`] hyper-parameters. Defaults are the paper's (`FcActor`, `rl/actor.py:10-26`):
/// 3 hidden layers of 1024 and dropout 0 (RLPD, DGN, RFT and TD3 set `dropout: 0`; IBRL uses 0.5).
#[derive(Config, Debug, PartialEq)]
pub struct ActorConfig {
    /// State dimension (the 3-frame stack: 57 for Lift).
    pub obs_dim: usize,
    /// Action dimension (7 for OSC_POSE + gripper).
    pub action_dim: usize,
    /// Width of every hidden layer.
    #[config(default = 1024)]
    pub hidden: usize,
    /// Number of hidden `[Linear → Dropout → ReLU]` blocks.
    #[config(default = 3)]
    pub num_layers: usize,
    /// Dropout probability after each hidden Linear (active only on an autodiff device in
    /// training mode, see [`Dropout::forward`]).
    #[config(default = 0.0)]
    pub dropout: f64,
    /// Weight and bias initialiser; the default is PyTorch's `nn.Linear` init.
    #[config(default = "torch_default_init()")]
    pub initializer: Initializer,
}

/// `[Linear → Dropout(p) → ReLU] × num_layers → Linear → tanh`, with dropout *before* the ReLU
/// as in `build_fc` (`rl/actor.py:10-26`). Output `μ(s) ∈ (−1, 1)^action_dim`.
///
/// (Dropout and ReLU commute — `relu(m·x/(1−p)) = m·relu(x)/(1−p)` for a 0/1 mask `m` — so the
/// order is kept for fidelity only.)
#[derive(Module, Debug)]
pub struct Actor {
    /// The hidden Linear layers, `obs_dim → hidden → … → hidden`.
    pub hidden: Vec<Linear>,
    /// Shared by all hidden blocks (it has no parameters).
    pub dropout: Dropout,
    /// `hidden → action_dim`, followed by tanh.
    pub head: Linear,
}

impl ActorConfig {
    /// Builds the actor on `device` (use an autodiff device to train it).
    pub fn init(&self, device: &Device) -> Actor {
        assert!(self.num_layers >= 1, "the actor needs at least one hidden layer");
        let linear =
            |i, o| LinearConfig::new(i, o).with_initializer(self.initializer.clone()).init(device);
        let hidden = (0..self.num_layers)
            .map(|k| linear(if k == 0 { self.obs_dim } else { self.hidden }, self.hidden))
            .collect();
        Actor {
            hidden,
            dropout: DropoutConfig::new(self.dropout).init(),
            head: linear(self.hidden, self.action_dim),
        }
    }

    /// Exact parameter count: `(obs+1)h + (L−1)(h+1)h + (h+1)a`.
    pub fn num_params(&self) -> usize {
        let (h, l) = (self.hidden, self.num_layers);
        (self.obs_dim + 1) * h + (l - 1) * (h + 1) * h + (h + 1) * self.action_dim
    }
}

impl Actor {
    /// `μ(s) = tanh(W_out · relu(drop(W_L … relu(drop(W_1 s + b_1)) …)) + b_out)`.
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]`
    /// - output: `[batch, action_dim]`
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<2> {
        let mut x = obs;
        for layer in &self.hidden {
            x = relu(self.dropout.forward(layer.forward(x)));
        }
        tanh(self.head.forward(x))
    }

    /// [`forward`](Self::forward) with given dropout masks, one `[batch, hidden]` tensor of
    /// `0` or `1/(1−p)` per hidden layer ([`dropout_masks`]) in place of burn's `Dropout`, which
    /// draws from the device RNG and is a no-op off the autodiff device. IBRL's target actor
    /// keeps dropout in its bootstraps (`q_agent.py:84-85, :423`): this is how, on a plain
    /// device, from the run's counter-based streams.
    pub fn forward_with_masks(&self, obs: Tensor<2>, masks: &[Tensor<2>]) -> Tensor<2> {
        assert_eq!(masks.len(), self.hidden.len(), "one dropout mask per hidden layer");
        let mut x = obs;
        for (layer, mask) in self.hidden.iter().zip(masks) {
            x = relu(layer.forward(x) * mask.clone());
        }
        tanh(self.head.forward(x))
    }

    /// The dropout probability of the hidden layers.
    pub fn dropout_prob(&self) -> f64 {
        self.dropout.prob
    }

    /// The hidden width (every hidden layer has it).
    pub fn hidden_width(&self) -> usize {
        self.hidden[0].weight.dims()[1]
    }

    /// `(obs_dim, action_dim)`.
    pub fn dims(&self) -> (usize, usize) {
        let [obs, _] = self.hidden[0].weight.dims();
        let [_, act] = self.head.weight.dims();
        (obs, act)
    }
}

/// Inverted-dropout masks for `layers` hidden layers of `[rows, width]`, row-major on the host:
/// each entry `1/(1−p)` with probability `1 − p`, else 0 (`torch.nn.Dropout` in training
/// mode), from `rng`, layer by layer.
pub fn dropout_mask_values(
    rng: &mut impl rand::Rng,
    p: f64,
    rows: usize,
    width: usize,
    layers: usize,
) -> Vec<Vec<f32>> {
    use rand::RngExt;
    let keep = (1.0 / (1.0 - p)) as f32;
    (0..layers)
        .map(|_| {
            (0..rows * width).map(|_| if rng.random::<f64>() < p { 0.0 } else { keep }).collect()
        })
        .collect()
}

/// [`dropout_mask_values`] as tensors on `device`.
pub fn dropout_masks(
    rng: &mut impl rand::Rng,
    p: f64,
    rows: usize,
    width: usize,
    layers: usize,
    device: &Device,
) -> Vec<Tensor<2>> {
    dropout_mask_values(rng, p, rows, width, layers)
        .iter()
        .map(|m| crate::tensors::matrix(m, rows, width, device))
        .collect()
}

/// [`BcPolicy`] hyper-parameters: the actor's shape (`StateBcPolicy`, `bc/bc_policy.py:110-167`:
/// 3×1024, no LayerNorm). Dropout defaults to 0 as in the DGN fork's BC configs; upstream IBRL
/// uses 0.5.
#[derive(Config, Debug, PartialEq)]
pub struct BcPolicyConfig {
    /// State dimension.
    pub obs_dim: usize,
    /// Action dimension.
    pub action_dim: usize,
    /// Width of every hidden layer.
    #[config(default = 1024)]
    pub hidden: usize,
    /// Number of hidden blocks.
    #[config(default = 3)]
    pub num_layers: usize,
    /// Dropout after each hidden Linear.
    #[config(default = 0.0)]
    pub dropout: f64,
    /// Weight and bias initialiser.
    #[config(default = "torch_default_init()")]
    pub initializer: Initializer,
}

impl BcPolicyConfig {
    /// The same network as an [`ActorConfig`].
    pub fn actor_config(&self) -> ActorConfig {
        ActorConfig::new(self.obs_dim, self.action_dim)
            .with_hidden(self.hidden)
            .with_num_layers(self.num_layers)
            .with_dropout(self.dropout)
            .with_initializer(self.initializer.clone())
    }

    /// Builds the policy on `device`.
    pub fn init(&self, device: &Device) -> BcPolicy {
        BcPolicy { net: self.actor_config().init(device) }
    }
}

/// A behaviour-cloning policy: `[Linear → Dropout → ReLU]×L → Linear → tanh`, like [`Actor`].
#[derive(Module, Debug)]
pub struct BcPolicy {
    /// The network.
    pub net: Actor,
}

impl BcPolicy {
    /// The deterministic action `π_BC(s)`.
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]` → `[batch, action_dim]`
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<2> {
        self.net.forward(obs)
    }

    /// The official BC loss (`bc_policy.py:160-167`): squared error *summed* over action dimensions,
    /// averaged over the batch, `(1/b) Σₙ ‖π(sₙ) − aₙ‖²`.
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]`, `actions`: `[batch, action_dim]` → `[1]`
    pub fn loss(&self, obs: Tensor<2>, actions: Tensor<2>) -> Tensor<1> {
        let [b, _] = actions.dims();
        (self.forward(obs) - actions).square().sum().div_scalar(b as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::TensorData;

    fn dev() -> Device {
        Device::flex()
    }

    fn constant(c: f64) -> Initializer {
        Initializer::Constant { value: c }
    }

    /// obs 2 → 3 → 3 → 1 with every weight and bias 0.1:
    /// `[1, 1]`: h₁ = 2·0.1 + 0.1 = 0.3, h₂ = 3·0.3·0.1 + 0.1 = 0.19, out = tanh(3·0.19·0.1 + 0.1);
    /// `[−1, −1]`: h₁ = −0.1 → relu 0, h₂ = 0.1, out = tanh(3·0.1·0.1 + 0.1) = tanh(0.13).
    #[test]
    fn exact_output_with_constant_weights() {
        let actor = ActorConfig::new(2, 1)
            .with_hidden(3)
            .with_num_layers(2)
            .with_initializer(constant(0.1))
            .init(&dev());
        let x = Tensor::<2>::from_data([[1.0, 1.0], [-1.0, -1.0]], &dev());
        let y = actor.forward(x).into_data().try_into_vec::<f32>().unwrap();
        let want = [(0.057f64 + 0.1).tanh(), 0.13f64.tanh()];
        for (g, w) in y.iter().zip(want) {
            assert!((*g as f64 - w).abs() < 1e-6, "{g} vs {w}");
        }
        assert_eq!(actor.dims(), (2, 1));
    }

    #[test]
    fn output_is_in_the_open_unit_box() {
        let actor =
            ActorConfig::new(4, 7).with_hidden(16).with_initializer(constant(1.0)).init(&dev());
        let y =
            actor.forward(Tensor::ones([3, 4], &dev())).into_data().try_into_vec::<f32>().unwrap();
        assert_eq!(y.len(), 21);
        assert!(y.iter().all(|v| *v <= 1.0 && *v > 0.99), "{y:?}");
    }

    #[test]
    fn param_count_and_display() {
        let cfg = ActorConfig::new(57, 7);
        let actor = cfg.init(&dev());
        // (57+1)·1024 + 2·(1024+1)·1024 + (1024+1)·7
        assert_eq!(cfg.num_params(), 2_165_767);
        assert_eq!(actor.num_params(), 2_165_767);
        let small = ActorConfig::new(3, 2).with_hidden(4).with_num_layers(2).init(&dev());
        let want = "\
Actor {
  hidden: Vec<0..2> {
    0: Linear {d_input: 3, d_output: 4, bias: true, params: 16}
    1: Linear {d_input: 4, d_output: 4, bias: true, params: 20}
  }
  dropout: Dropout {prob: 0}
  head: Linear {d_input: 4, d_output: 2, bias: true, params: 10}
  params: 46
}";
        assert_eq!(format!("{small}"), want);
    }

    /// Dropout acts only on an autodiff device; `valid()` (and a plain device) is deterministic.
    #[test]
    fn dropout_only_in_training() {
        let ad = dev().autodiff();
        ad.seed(3);
        let actor = ActorConfig::new(5, 2).with_hidden(64).with_dropout(0.5).init(&ad);
        let x = Tensor::<2>::random([8, 5], burn::tensor::Distribution::Default, &ad);
        let a = actor.forward(x.clone()).into_data();
        let b = actor.forward(x.clone()).into_data();
        assert_ne!(a, b, "training-mode dropout should resample its mask");
        let eval = actor.valid();
        let xv = x.clone().without_autodiff();
        let c = eval.forward(xv.clone()).into_data();
        assert_eq!(c, eval.forward(xv).into_data());
    }

    /// Masks are 0 or 1/(1−p) at rate p; a forward with all-ones masks is the plain forward, and
    /// with masks it equals the hand-masked layers.
    #[test]
    fn explicit_dropout_masks() {
        let mut rng = crate::rng::stream_rng(1, crate::rng::Stream::Update, 0);
        let m = dropout_masks(&mut rng, 0.5, 100, 40, 1, &dev());
        let v = m[0].clone().into_data().try_into_vec::<f32>().unwrap();
        assert!(v.iter().all(|x| *x == 0.0 || *x == 2.0));
        let zeros = v.iter().filter(|x| **x == 0.0).count() as f64 / v.len() as f64;
        // 4000 Bernoulli(0.5) draws: 5 s.e. = 5·√(0.25/4000) ≈ 0.04.
        assert!((zeros - 0.5).abs() < 0.04, "{zeros}");
        let actor = ActorConfig::new(3, 2).with_hidden(8).with_dropout(0.5).init(&dev());
        let x = Tensor::<2>::random([4, 3], burn::tensor::Distribution::Default, &dev());
        let ones: Vec<Tensor<2>> = (0..3).map(|_| Tensor::ones([4, 8], &dev())).collect();
        let plain = actor.forward(x.clone()).into_data().try_into_vec::<f32>().unwrap();
        let with = actor.forward_with_masks(x.clone(), &ones).into_data();
        assert_eq!(with.try_into_vec::<f32>().unwrap(), plain);
        let masks = dropout_masks(&mut rng, 0.5, 4, 8, 3, &dev());
        let mut h = x.clone();
        for (l, m) in actor.hidden.iter().zip(&masks) {
            h = relu(l.forward(h) * m.clone());
        }
        let want = tanh(actor.head.forward(h)).into_data().try_into_vec::<f32>().unwrap();
        let got = actor.forward_with_masks(x, &masks).into_data().try_into_vec::<f32>().unwrap();
        assert_eq!(got, want);
        assert_ne!(got, plain);
        assert_eq!((actor.dropout_prob(), actor.hidden_width()), (0.5, 8));
    }

    #[test]
    fn bc_policy_has_the_actor_shape_and_summed_mse() {
        let cfg = BcPolicyConfig::new(57, 7);
        assert_eq!(cfg.init(&dev()).num_params(), ActorConfig::new(57, 7).num_params());
        // All weights 0 → π(s) = tanh(0) = 0; loss = mean over batch of Σ a².
        let bc = BcPolicyConfig::new(2, 2)
            .with_hidden(3)
            .with_initializer(Initializer::Zeros)
            .init(&dev());
        let obs = Tensor::<2>::ones([2, 2], &dev());
        let act = Tensor::<2>::from_data(TensorData::from([[0.5f32, -0.5], [1.0, 0.0]]), &dev());
        let loss = bc.loss(obs, act).into_scalar::<f32>();
        assert!((loss - (0.5 + 1.0) / 2.0).abs() < 1e-7, "{loss}");
    }
}
