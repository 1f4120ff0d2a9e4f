//! The REDQ-style critic ensemble (`MultiFcQ`, `rl/critic.py:163-277`), batched across members.

use burn::config::Config;
use burn::module::{Content, DisplaySettings, Module, ModuleDisplay, Param};
use burn::nn::{Initializer, LayerNorm, LayerNormConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Int, Tensor};

use rand::{Rng, RngExt};

use super::torch_default_init;

/// [`EnsembleLinear`] hyper-parameters.
#[derive(Config, Debug, PartialEq)]
pub struct EnsembleLinearConfig {
    /// Ensemble members.
    pub members: usize,
    /// Input features.
    pub d_input: usize,
    /// Output features.
    pub d_output: usize,
    /// Weight initialiser (fan-in `d_input`); the default, `U(±1/√d_input)`, is the official
    /// `_MultiLinear`'s `kaiming_uniform_(a=√5)`.
    #[config(default = "torch_default_init()")]
    pub initializer: Initializer,
    /// Bias initialiser; the official bias starts at 0.
    #[config(default = "Initializer::Zeros")]
    pub bias_initializer: Initializer,
}

/// `members` independent Linear layers applied in one batched matmul:
/// `yₖ = xₖ Wₖ + bₖ`, `k = 1..members`.
///
/// As in the official `_MultiLinear` (`rl/critic.py:171-183`) the bias is **one scalar per member**
/// (shape `[members, 1, 1]`), not one per output unit.
#[derive(Module, Debug)]
#[module(custom_display)]
pub struct EnsembleLinear {
    /// `[members, d_input, d_output]`.
    pub weight: Param<Tensor<3>>,
    /// `[members, 1, 1]`, broadcast over batch and outputs.
    pub bias: Param<Tensor<3>>,
}

impl EnsembleLinearConfig {
    /// Builds the layer on `device`.
    pub fn init(&self, device: &Device) -> EnsembleLinear {
        let (m, i, o) = (self.members, self.d_input, self.d_output);
        EnsembleLinear {
            weight: self.initializer.init_with([m, i, o], Some(i), Some(o), device),
            bias: self.bias_initializer.init_with([m, 1, 1], Some(i), Some(o), device),
        }
    }
}

impl EnsembleLinear {
    /// `y[k] = x[k] · W[k] + b[k]`.
    ///
    /// # Shapes
    /// - `x`: `[members, batch, d_input]`
    /// - output: `[members, batch, d_output]`
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let [m, b, _] = x.dims();
        let [_, _, o] = self.weight.dims();
        x.matmul(self.weight.val()) + self.bias.val().expand([m, b, o])
    }

    /// The layers of members `idx` only, as a layer of their own.
    pub fn select_members(&self, idx: Tensor<1, Int>) -> EnsembleLinear {
        EnsembleLinear {
            weight: Param::from_tensor(self.weight.val().select(0, idx.clone())),
            bias: Param::from_tensor(self.bias.val().select(0, idx)),
        }
    }

    /// `(members, d_input, d_output)`.
    pub fn dims(&self) -> (usize, usize, usize) {
        let [m, i, o] = self.weight.dims();
        (m, i, o)
    }
}

impl ModuleDisplay for EnsembleLinear {
    fn custom_settings(&self) -> Option<DisplaySettings> {
        DisplaySettings::new().with_new_line_after_attribute(false).optional()
    }

    fn custom_content(&self, content: Content) -> Option<Content> {
        let (m, i, o) = self.dims();
        content
            .add("members", &m)
            .add("d_input", &i)
            .add("d_output", &o)
            .add("bias", &String::from("scalar per member"))
            .optional()
    }
}

/// [`CriticEnsemble`] hyper-parameters. Defaults are the paper's: 5 members, 3 hidden layers of
/// 1024, LayerNorm on (`num_q 5 / layer_norm 1 / hidden 1024`, every state config).
#[derive(Config, Debug, PartialEq)]
pub struct CriticEnsembleConfig {
    /// State dimension.
    pub obs_dim: usize,
    /// Action dimension.
    pub action_dim: usize,
    /// Ensemble members (`num_q`).
    #[config(default = 5)]
    pub members: usize,
    /// Width of every hidden layer.
    #[config(default = 1024)]
    pub hidden: usize,
    /// Number of hidden `[Linear → LayerNorm → ReLU]` blocks.
    #[config(default = 3)]
    pub num_layers: usize,
    /// LayerNorm after each hidden Linear.
    #[config(default = true)]
    pub layer_norm: bool,
    /// Weight initialiser of every layer.
    #[config(default = "torch_default_init()")]
    pub initializer: Initializer,
}

/// An ensemble of Q-functions
/// `Qₖ(s, a) = W_outₖ · relu(LN(W_Lₖ … relu(LN(W_1ₖ [s, a] + b_1ₖ)) …)) + b_outₖ`,
/// all members evaluated together: weights are `[members, in, out]` tensors and each layer is
/// one batched matmul, no per-member loop.
///
/// As in the official code, each LayerNorm's affine parameters are **shared across members** (one
/// `nn.LayerNorm(hidden)` applied to the `[batch, members, hidden]` activations), and each
/// Linear has one scalar bias per member ([`EnsembleLinear`]).
#[derive(Module, Debug)]
pub struct CriticEnsemble {
    /// Hidden layers, `obs+act → hidden → … → hidden`.
    pub hidden: Vec<EnsembleLinear>,
    /// One per hidden layer, or empty when `layer_norm` is off.
    pub norms: Vec<LayerNorm>,
    /// `hidden → 1`.
    pub head: EnsembleLinear,
}

impl CriticEnsembleConfig {
    /// Builds the ensemble on `device`.
    pub fn init(&self, device: &Device) -> CriticEnsemble {
        assert!(self.num_layers >= 1 && self.members >= 1);
        let linear = |i, o| {
            EnsembleLinearConfig::new(self.members, i, o)
                .with_initializer(self.initializer.clone())
                .init(device)
        };
        let d_in = self.obs_dim + self.action_dim;
        CriticEnsemble {
            hidden: (0..self.num_layers)
                .map(|k| linear(if k == 0 { d_in } else { self.hidden }, self.hidden))
                .collect(),
            norms: if self.layer_norm {
                (0..self.num_layers)
                    .map(|_| LayerNormConfig::new(self.hidden).init(device))
                    .collect()
            } else {
                Vec::new()
            },
            head: linear(self.hidden, 1),
        }
    }

    /// Exact parameter count, `i = obs + act`: per member `i·h + (L−1)h² + h` weights and `L+1`
    /// scalar biases, plus `2h` shared LayerNorm parameters per hidden layer.
    pub fn num_params(&self) -> usize {
        let (m, h, l) = (self.members, self.hidden, self.num_layers);
        let i = self.obs_dim + self.action_dim;
        let weights = m * (i * h + (l - 1) * h * h + h);
        let biases = m * (l + 1);
        let norms = if self.layer_norm { 2 * h * l } else { 0 };
        weights + biases + norms
    }
}

impl CriticEnsemble {
    /// All members' Q-values for a batch of `(s, a)` pairs.
    ///
    /// # Shapes
    /// - `obs`: `[batch, obs_dim]`, `action`: `[batch, action_dim]`
    /// - output: `[members, batch]`
    pub fn forward(&self, obs: Tensor<2>, action: Tensor<2>) -> Tensor<2> {
        self.forward_input(Tensor::cat(vec![obs, action], 1))
    }

    /// As [`forward`](Self::forward) on the already concatenated input `[s, a]`.
    ///
    /// # Shapes
    /// - `input`: `[batch, obs_dim + action_dim]`
    /// - output: `[members, batch]`
    pub fn forward_input(&self, input: Tensor<2>) -> Tensor<2> {
        let [b, i] = input.dims();
        let m = self.members();
        self.forward_members(input.unsqueeze::<3>().expand([m, b, i]))
    }

    /// Each member on its own input batch.
    ///
    /// # Shapes
    /// - `input`: `[members, batch, obs_dim + action_dim]`
    /// - output: `[members, batch]`
    pub fn forward_members(&self, input: Tensor<3>) -> Tensor<2> {
        let [m, b, _] = input.dims();
        let mut x = input;
        for (k, layer) in self.hidden.iter().enumerate() {
            x = layer.forward(x);
            if let Some(norm) = self.norms.get(k) {
                x = norm.forward(x);
            }
            x = relu(x);
        }
        self.head.forward(x).reshape([m, b])
    }

    /// Members `idx` as an ensemble of their own, LayerNorms still shared. The TD target's min
    /// over 2 drawn target critics needs only those 2: the official code evaluates all 5 and
    /// indexes (`critic.py:269-277`); the values are the same, at 2/5 of the matmuls.
    pub fn select_members(&self, idx: Tensor<1, Int>) -> CriticEnsemble {
        CriticEnsemble {
            hidden: self.hidden.iter().map(|l| l.select_members(idx.clone())).collect(),
            norms: self.norms.clone(),
            head: self.head.select_members(idx),
        }
    }

    /// Number of members.
    pub fn members(&self) -> usize {
        self.head.dims().0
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
    use burn::nn::LinearConfig;
    use burn::tensor::{Distribution, TensorData};

    fn dev() -> Device {
        Device::flex()
    }

    fn param3(data: TensorData) -> Param<Tensor<3>> {
        Param::from_tensor(Tensor::from_data(data, &dev()))
    }

    fn vec_of(t: Tensor<2>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    /// Two members, s ∈ ℝ¹, a ∈ ℝ¹, one hidden layer of 2 with LayerNorm, at (s, a) = (1, 3):
    /// member 0: W = I → h = [1, 3] → LN = [−1, 1]/√(1+1e-5) → relu [0, 0.99999…] →
    ///   W_out = [1, 1]ᵀ, b = 0.5 → 0.5 + 1/√(1+1e-5);
    /// member 1: W = swap, b = 1 → h = [4, 2] → LN = [1, −1]/√(1+1e-5) → relu [1/√…, 0] →
    ///   W_out = [2, 0]ᵀ, b = −1 → −1 + 2/√(1+1e-5).
    #[test]
    fn exact_output_by_hand() {
        let mut q = CriticEnsembleConfig::new(1, 1)
            .with_members(2)
            .with_hidden(2)
            .with_num_layers(1)
            .init(&dev());
        q.hidden[0].weight =
            param3(TensorData::from([[[1.0f32, 0.0], [0.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]]]));
        q.hidden[0].bias = param3(TensorData::from([[[0.0f32]], [[1.0]]]));
        q.head.weight = param3(TensorData::from([[[1.0f32], [1.0]], [[2.0], [0.0]]]));
        q.head.bias = param3(TensorData::from([[[0.5f32]], [[-1.0]]]));
        let s = Tensor::<2>::from_data([[1.0]], &dev());
        let a = Tensor::<2>::from_data([[3.0]], &dev());
        let out = q.forward(s, a);
        assert_eq!(out.dims(), [2, 1]);
        let r = 1.0 / (1.0f64 + 1e-5).sqrt();
        let want = [0.5 + r, -1.0 + 2.0 * r];
        for (g, w) in vec_of(out).iter().zip(want) {
            assert!((*g as f64 - w).abs() < 1e-6, "{g} vs {w}");
        }
    }

    /// Without LayerNorm and every weight 0.1 (biases 0): input [1, 1] → hidden 3 → hidden 3 → 1:
    /// h₁ = 0.2, h₂ = 3·0.2·0.1 = 0.06, Q = 3·0.06·0.1 = 0.018 for every member.
    #[test]
    fn exact_output_with_constant_weights() {
        let q = CriticEnsembleConfig::new(1, 1)
            .with_hidden(3)
            .with_num_layers(2)
            .with_layer_norm(false)
            .with_initializer(Initializer::Constant { value: 0.1 })
            .init(&dev());
        let out = q.forward(Tensor::ones([4, 1], &dev()), Tensor::ones([4, 1], &dev()));
        assert_eq!(out.dims(), [5, 4]);
        assert!(vec_of(out).iter().all(|v| (*v - 0.018).abs() < 1e-7));
    }

    /// The batched forward equals a per-member loop of plain burn Linear + LayerNorm layers
    /// carrying member k's slice of the weights.
    #[test]
    fn batched_equals_per_member_loop() {
        let d = dev();
        d.seed(7);
        let cfg = CriticEnsembleConfig::new(6, 3).with_hidden(16).with_members(4);
        let mut q = cfg.init(&d);
        // Non-trivial biases and LayerNorm affine parameters.
        for layer in q.hidden.iter_mut().chain(std::iter::once(&mut q.head)) {
            layer.bias =
                Param::from_tensor(Tensor::random([4, 1, 1], Distribution::Normal(0.0, 1.0), &d));
        }
        for norm in &mut q.norms {
            norm.gamma =
                Param::from_tensor(Tensor::random([16], Distribution::Normal(1.0, 0.3), &d));
            norm.beta =
                Some(Param::from_tensor(Tensor::random([16], Distribution::Normal(0.0, 0.3), &d)));
        }
        let s = Tensor::<2>::random([5, 6], Distribution::Normal(0.0, 1.0), &d);
        let a = Tensor::<2>::random([5, 3], Distribution::Normal(0.0, 1.0), &d);
        let batched = vec_of(q.forward(s.clone(), a.clone()));
        let input = Tensor::cat(vec![s, a], 1);
        for k in 0..4 {
            let member = |layer: &EnsembleLinear| {
                let (_, i, o) = layer.dims();
                let mut lin = LinearConfig::new(i, o).init(&d);
                lin.weight = Param::from_tensor(layer.weight.val().narrow(0, k, 1).reshape([i, o]));
                lin.bias = Some(Param::from_tensor(
                    layer.bias.val().narrow(0, k, 1).reshape([1]).expand([o]),
                ));
                lin
            };
            let mut x = input.clone();
            for (layer, norm) in q.hidden.iter().zip(&q.norms) {
                x = relu(norm.forward(member(layer).forward(x)));
            }
            let qk = vec_of(member(&q.head).forward(x));
            for (n, v) in qk.iter().enumerate() {
                let w = batched[k * 5 + n];
                assert!((v - w).abs() <= 1e-5 * w.abs().max(1.0), "member {k} row {n}: {v} vs {w}");
            }
        }
    }

    #[test]
    fn param_count_and_display() {
        let cfg = CriticEnsembleConfig::new(57, 7);
        // 5·(64·1024 + 2·1024² + 1024) weights + 5·4 scalar biases + 3·2·1024 LayerNorm
        assert_eq!(cfg.num_params(), 10_824_724);
        assert_eq!(cfg.init(&dev()).num_params(), 10_824_724);
        let small =
            CriticEnsembleConfig::new(2, 1).with_hidden(4).with_members(2).with_num_layers(1);
        let q = small.init(&dev());
        assert_eq!(q.num_params(), small.num_params());
        assert_eq!(q.num_params(), 2 * (3 * 4 + 4) + 2 * 2 + 2 * 4);
        let want = "\
CriticEnsemble {
  hidden: Vec<0..1> {
    0: EnsembleLinear {members: 2, d_input: 3, d_output: 4, bias: scalar per member, params: 26}
  }
  norms: Vec<0..1> {
    0: LayerNorm {d_model: 4, epsilon: 0.00001, bias: true, params: 8}
  }
  head: EnsembleLinear {members: 2, d_input: 4, d_output: 1, bias: scalar per member, params: 10}
  params: 44
}";
        assert_eq!(format!("{q}"), want);
    }

    /// The ensemble's custom `[members, in, out]` parameters survive a burnpack round trip.
    #[test]
    fn record_round_trip() {
        let d = dev();
        let cfg = CriticEnsembleConfig::new(4, 2).with_hidden(8);
        let q = cfg.init(&d);
        let (s, a) = (Tensor::<2>::ones([3, 4], &d), Tensor::<2>::ones([3, 2], &d));
        let before = q.forward(s.clone(), a.clone()).into_data();
        let bytes = q.into_record().into_bytes().unwrap();
        let back = cfg.init(&d).load_record(burn::store::ModuleRecord::from_bytes(bytes).unwrap());
        assert_eq!(back.forward(s, a).into_data(), before);
    }

    /// A plain-device copy (`valid()`) still passes `∂Q/∂a` to an autodiff input, identical to
    /// the tracked critic's, without computing weight gradients: the cheap way to form TD3's
    /// actor loss `−min Q(s, π(s))`.
    #[test]
    fn frozen_copy_passes_action_gradients() {
        let ad = dev().autodiff();
        ad.seed(5);
        let q = CriticEnsembleConfig::new(3, 2).with_hidden(8).init(&ad);
        let s = Tensor::<2>::random([4, 3], Distribution::Normal(0.0, 1.0), &ad);
        let a0 = Tensor::<2>::random([4, 2], Distribution::Normal(0.0, 1.0), &ad);
        let grad_a = |critic: &CriticEnsemble| {
            let a = a0.clone().detach().require_grad();
            let grads = (-critic.forward(s.clone(), a.clone()).min_dim(0).mean()).backward();
            (vec_of(a.grad(&grads).unwrap()), critic.hidden[0].weight.grad(&grads).is_some())
        };
        let (tracked, tracked_w) = grad_a(&q);
        let (frozen, frozen_w) = grad_a(&q.valid());
        assert!(tracked_w && !frozen_w);
        assert!(tracked.iter().any(|g| *g != 0.0));
        for (t, f) in tracked.iter().zip(&frozen) {
            assert!((t - f).abs() <= 1e-6 * t.abs().max(1.0), "{t} vs {f}");
        }
    }

    /// Gradients reach every member's weights through the batched matmul.
    #[test]
    fn gradients_reach_every_member() {
        let ad = dev().autodiff();
        let q = CriticEnsembleConfig::new(3, 2).with_hidden(8).init(&ad);
        let s = Tensor::<2>::random([4, 3], Distribution::Normal(0.0, 1.0), &ad);
        let a = Tensor::<2>::random([4, 2], Distribution::Normal(0.0, 1.0), &ad);
        let grads = q.forward(s, a).sum().backward();
        let g = q.hidden[0].weight.grad(&grads).expect("first-layer grad");
        let per_member =
            g.abs().sum_dim(2).sum_dim(1).reshape([5]).into_data().try_into_vec::<f32>().unwrap();
        assert!(per_member.iter().all(|v| *v > 0.0), "{per_member:?}");
        assert!(q.head.bias.grad(&grads).is_some());
    }

    /// A selected sub-ensemble gives exactly the selected members' rows of the full forward,
    /// in the order drawn (the TD target relies on it).
    #[test]
    fn selected_members_match_the_full_ensemble() {
        let d = dev();
        d.seed(3);
        let q = CriticEnsembleConfig::new(6, 2).with_hidden(32).init(&d);
        let s = Tensor::<2>::random([9, 6], Distribution::Normal(0.0, 1.0), &d);
        let a = Tensor::<2>::random([9, 2], Distribution::Uniform(-1.0, 1.0), &d);
        let full = vec_of(q.forward(s.clone(), a.clone())); // [5, 9]
        let idx = Tensor::<1, Int>::from_data(TensorData::new(vec![4i64, 1], [2]), &d);
        let sub = q.select_members(idx);
        assert_eq!(sub.members(), 2);
        let part = vec_of(sub.forward(s, a)); // [2, 9]
        for (row, member) in [4usize, 1].iter().enumerate() {
            for i in 0..9 {
                let (p, f) = (part[row * 9 + i], full[member * 9 + i]);
                assert!(
                    (p - f).abs() <= 1e-6 * f.abs().max(1.0),
                    "member {member} row {i}: {p} vs {f}"
                );
            }
        }
    }
}
