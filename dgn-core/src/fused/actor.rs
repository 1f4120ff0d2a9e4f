//! The TD3 actor's learner on flat buffers: a hand-written forward and backward of
//! [`Actor`](crate::nets::Actor) (`[Linear → Dropout → ReLU]×L → Linear → tanh`; dropout 0 as
//! RLPD and DGN run it, or IBRL's 0.5 with masks the caller draws) with Adam and the Polyak
//! target in one pass. burn keeps the module: the agent rebuilds its rollout copy from these
//! buffers after each step.
//!
//! ```text
//! forward   a_l = relu((a_{l−1} W_l + b_l) ⊙ m_l)   μ = tanh(a_L W_head + b_head)   (m_l = 1: no dropout)
//! backward  ∂u = ∂μ (1 − μ²)                       ∂W_head = a_Lᵀ ∂u    ∂b_head = Σ_B ∂u
//!           ∂z_l = ∂a_l·[a_l > 0]·m_l               ∂W_l = a_{l−1}ᵀ ∂z_l  ∂b_l = Σ_B ∂z_l
//!           ∂a_{l−1} = ∂z_l W_lᵀ
//! ```
//!
//! Tasks are fixed 128-row blocks (bias-gradient partial sums per block, added in block order)
//! and 128-column weight-gradient blocks, every GEMM single-threaded: the same bits on any
//! thread count.

use std::path::Path;

use burn::module::Param;
use burn::nn::DropoutConfig;
use burn::tensor::{Device, Tensor, TensorData};
use rayon::prelude::*;

use super::adam::{AdamHyper, TrainedParams};
use super::kernels::{axpy, matmul, relu_mask_row, SharedMut};
use super::Params;
use crate::nets::Actor;
use crate::tensors::host;

const ROWS: usize = 128;
const COLS: usize = 128;

/// The actor, its Polyak target and its Adam state as flat buffers.
#[derive(Debug)]
pub struct FusedActor {
    /// `[obs, h, …, h, action]`.
    dims: Vec<usize>,
    /// `(weight, bias)` offsets per layer, the head last; weights `[in, out]` as burn's Linear.
    offsets: Vec<(usize, usize)>,
    len: usize,
    p: TrainedParams,
    /// Post-activation outputs of the last online forward, per layer (`[B, d_l]`; the last is μ).
    acts: Vec<Vec<f32>>,
    /// Per-block bias-gradient partial sums.
    part: Vec<f32>,
    batch: usize,
    /// The hidden layers' dropout probability (IBRL's 0.5); its masks come from the caller.
    dropout: f64,
    /// The dropout masks of the last online forward, per hidden layer (`[B, h]`; empty: none).
    masks: Vec<Vec<f32>>,
}

impl FusedActor {
    /// Copies `online` and `target` (same structure); Adam starts fresh. With dropout, the
    /// training forward takes explicit masks ([`forward_masked`](Self::forward_masked)).
    pub fn from_modules(online: &Actor, target: &Actor, hyper: AdamHyper) -> Result<Self, String> {
        let dims = dims_of(online)?;
        if dims_of(target)? != dims {
            return Err(format!(
                "actor target {:?} differs from the actor {dims:?}",
                dims_of(target)?
            ));
        }
        let mut offsets = Vec::new();
        let mut len = 0;
        for w in dims.windows(2) {
            offsets.push((len, len + w[0] * w[1]));
            len += w[0] * w[1] + w[1];
        }
        let mut f = Self {
            p: TrainedParams::new(vec![0.0; len], vec![0.0; len], hyper),
            acts: Vec::new(),
            part: Vec::new(),
            batch: 0,
            dropout: online.dropout.prob,
            masks: Vec::new(),
            dims,
            offsets,
            len,
        };
        f.p.online = f.flatten(online);
        f.p.target = f.flatten(target);
        Ok(f)
    }

    /// Parameters of the actor.
    pub fn num_params(&self) -> usize {
        self.len
    }

    fn flatten(&self, a: &Actor) -> Vec<f32> {
        let a = burn::module::Module::valid(a);
        let mut out = vec![0f32; self.len];
        let layers = a.hidden.iter().chain(std::iter::once(&a.head));
        for (layer, &(w, b)) in layers.zip(&self.offsets) {
            let wv = host(layer.weight.val());
            out[w..w + wv.len()].copy_from_slice(&wv);
            let bv = host(layer.bias.as_ref().expect("burn Linear with bias").val());
            out[b..b + bv.len()].copy_from_slice(&bv);
        }
        out
    }

    /// Replaces the target parameters (checkpoint load).
    pub fn set_target(&mut self, target: &Actor) -> Result<(), String> {
        if dims_of(target)? != self.dims {
            return Err(format!(
                "actor target {:?} differs from {:?}",
                dims_of(target)?,
                self.dims
            ));
        }
        self.p.target = self.flatten(target);
        Ok(())
    }

    /// The online or target parameters as a burn module on `device` (with this dropout
    /// probability, which burn applies only on an autodiff device).
    pub fn to_module(&self, which: Params, device: &Device) -> Actor {
        let theta = self.p.get(which);
        let linear = |l: usize| {
            let (w, b) = self.offsets[l];
            let (i, o) = (self.dims[l], self.dims[l + 1]);
            let data = |off: usize, n: usize, shape: Vec<usize>| {
                TensorData::new(theta[off..off + n].to_vec(), shape)
            };
            burn::nn::Linear {
                weight: Param::from_tensor(Tensor::from_data(data(w, i * o, vec![i, o]), device)),
                bias: Some(Param::from_tensor(Tensor::from_data(data(b, o, vec![o]), device))),
            }
        };
        let n = self.offsets.len();
        Actor {
            hidden: (0..n - 1).map(linear).collect(),
            dropout: DropoutConfig::new(self.dropout).init(),
            head: linear(n - 1),
        }
    }

    /// The hidden layers' dropout probability.
    pub fn dropout(&self) -> f64 {
        self.dropout
    }

    /// The hidden width (of the first hidden layer; all are equal in [`Actor`]).
    pub fn dims_hidden(&self) -> usize {
        self.dims[1]
    }

    /// Number of hidden layers.
    pub fn hidden_layers(&self) -> usize {
        self.dims.len() - 2
    }

    /// `μ(obs)` of the chosen parameters without dropout, `[B, action]`; an online forward keeps
    /// its activations for [`step`](Self::step).
    pub fn forward(&mut self, which: Params, obs: &[f32], b: usize) -> Vec<f32> {
        self.forward_masked(which, obs, b, None)
    }

    /// [`forward`](Self::forward) with dropout masks (`masks[l]` is `[B, h]`, entries 0 or
    /// `1/(1−p)`, [`crate::nets::dropout_mask_values`]): `a_l = relu((a_{l−1} W_l + b_l) ⊙ m_l)`,
    /// as [`Actor::forward_with_masks`](crate::nets::Actor::forward_with_masks).
    pub fn forward_masked(
        &mut self,
        which: Params,
        obs: &[f32],
        b: usize,
        masks: Option<&[Vec<f32>]>,
    ) -> Vec<f32> {
        let d = &self.dims;
        if let Some(m) = masks {
            assert_eq!(m.len(), d.len() - 2, "one dropout mask per hidden layer");
        }
        assert_eq!(obs.len(), b * d[0], "actor input is [batch, obs_dim]");
        let theta = self.p.get(which);
        let n = self.offsets.len();
        self.acts.resize_with(n, Vec::new);
        for (l, a) in self.acts.iter_mut().enumerate() {
            a.resize(b * d[l + 1], 0.0);
        }
        self.batch = b;
        for l in 0..n {
            let (i, o) = (d[l], d[l + 1]);
            let (w, bias) = self.offsets[l];
            let (before, rest) = self.acts.split_at_mut(l);
            let input: &[f32] = before.last().map(|v| v.as_slice()).unwrap_or(obs);
            let out = &mut rest[0];
            let last = l + 1 == n;
            out.par_chunks_mut(ROWS * o).enumerate().for_each(|(c, rows)| {
                let r0 = c * ROWS;
                let m = rows.len() / o;
                // SAFETY: `rows` is this task's block; the input and weights are read-only.
                unsafe {
                    let x = input[r0 * i..].as_ptr();
                    matmul(
                        m,
                        o,
                        i,
                        rows.as_mut_ptr(),
                        o,
                        false,
                        x,
                        i,
                        1,
                        theta[w..].as_ptr(),
                        o,
                        1,
                    );
                }
                let bv = &theta[bias..bias + o];
                let mask = masks.filter(|_| !last).map(|mk| &mk[l][r0 * o..(r0 + m) * o]);
                for (j, row) in rows.chunks_exact_mut(o).enumerate() {
                    let mrow = mask.map(|m| &m[j * o..(j + 1) * o]);
                    for (k, (v, b)) in row.iter_mut().zip(bv).enumerate() {
                        *v = if last {
                            (*v + b).tanh()
                        } else if let Some(m) = mrow {
                            ((*v + b) * m[k]).max(0.0)
                        } else {
                            (*v + b).max(0.0)
                        };
                    }
                }
            });
        }
        if which == Params::Online {
            self.masks = masks.map(|m| m.to_vec()).unwrap_or_default();
        }
        self.acts[n - 1].clone()
    }

    /// One actor step from `∂L/∂μ` (`[B, action]`) at the last online forward: the gradient of
    /// every parameter, Adam at `lr`, then the target moves `tau` toward the new parameters.
    pub fn step(&mut self, obs: &[f32], d_mu: &[f32], lr: f64, tau: f64) {
        self.backward(obs, d_mu);
        self.p.step(lr, tau);
    }

    /// A step that leaves the target where it is (RFT's pretraining, BC), the gradient first
    /// scaled to global L2 norm ≤ `max_grad_norm` as `torch.nn.utils.clip_grad_norm_` does
    /// (`scale = max / (‖g‖ + 1e-6)` when below 1). Returns the norm before clipping.
    pub fn step_untargeted(
        &mut self,
        obs: &[f32],
        d_mu: &[f32],
        lr: f64,
        max_grad_norm: Option<f64>,
    ) -> f64 {
        self.backward(obs, d_mu);
        let norm = self.p.grad.iter().map(|g| (*g as f64) * (*g as f64)).sum::<f64>().sqrt();
        if let Some(max) = max_grad_norm {
            let scale = max / (norm + 1e-6);
            if scale < 1.0 {
                self.p.grad.iter_mut().for_each(|g| *g *= scale as f32);
            }
        }
        self.p.step_untargeted(lr);
        norm
    }

    /// Fills the gradient of every parameter from `∂L/∂μ` at the last online forward.
    fn backward(&mut self, obs: &[f32], d_mu: &[f32]) {
        let b = self.batch;
        let d = self.dims.clone();
        let n = self.offsets.len();
        assert_eq!(d_mu.len(), b * d[n], "∂L/∂μ is [batch, action]");
        let blocks = b.div_ceil(ROWS);
        let width: usize = d[1..].iter().sum();
        self.part.clear();
        self.part.resize(blocks * width, 0.0);
        // ∂u = ∂μ (1 − μ²) into the head's slot of a scratch gradient chain.
        let mut dz: Vec<f32> =
            d_mu.iter().zip(&self.acts[n - 1]).map(|(g, mu)| g * (1.0 - mu * mu)).collect();
        let theta = &self.p.online;
        let masks = &self.masks;
        let grad = SharedMut(self.p.grad.as_mut_ptr());
        let part = SharedMut(self.part.as_mut_ptr());
        let mut col = width;
        for l in (0..n).rev() {
            let (i, o) = (d[l], d[l + 1]);
            let (w, bias) = self.offsets[l];
            col -= o;
            let input: &[f32] = if l == 0 { obs } else { &self.acts[l - 1] };
            // Bias partial sums per row block, then ∂W = inputᵀ ∂z by column block.
            dz.par_chunks(ROWS * o).enumerate().for_each(|(c, rows)| {
                // SAFETY: block c's own partial-sum row.
                let p = unsafe { part.slice(c * width + col, o) };
                rows.chunks_exact(o).for_each(|r| axpy(p, 1.0, r));
            });
            let cols: Vec<usize> = (0..o).step_by(COLS).collect();
            cols.par_iter().for_each(|&c0| {
                let nc = COLS.min(o - c0);
                // SAFETY: columns c0..c0+nc of this layer's ∂W belong to this task alone.
                unsafe {
                    let dst = grad.ptr().add(w + c0);
                    let rhs = dz[c0..].as_ptr();
                    matmul(i, nc, b, dst, o, false, input.as_ptr(), 1, i, rhs, o, 1);
                }
            });
            // SAFETY: the parallel regions above have ended; the bias slot is disjoint from ∂W.
            let gb = unsafe { grad.slice(bias, o) };
            gb.fill(0.0);
            for c in 0..blocks {
                axpy(gb, 1.0, &self.part[c * width + col..c * width + col + o]);
            }
            if l > 0 {
                // ∂a_{l−1} = ∂z Wᵀ, masked by the ReLU of layer l − 1.
                let below = &self.acts[l - 1];
                let mut next = vec![0f32; b * i];
                next.par_chunks_mut(ROWS * i).enumerate().for_each(|(c, rows)| {
                    let r0 = c * ROWS;
                    let m = rows.len() / i;
                    // SAFETY: `rows` is this task's block.
                    unsafe {
                        let lhs = dz[r0 * o..].as_ptr();
                        matmul(
                            m,
                            i,
                            o,
                            rows.as_mut_ptr(),
                            i,
                            false,
                            lhs,
                            o,
                            1,
                            theta[w..].as_ptr(),
                            1,
                            o,
                        );
                    }
                    let pairs = rows.chunks_exact_mut(i).zip(below[r0 * i..].chunks_exact(i));
                    for (j, (r, a)) in pairs.enumerate() {
                        relu_mask_row(r, a);
                        // ∂z = ∂a ⊙ [a > 0] ⊙ m: a dropped unit is already 0 there.
                        if let Some(mk) = masks.get(l - 1) {
                            let mrow = &mk[(r0 + j) * i..(r0 + j + 1) * i];
                            r.iter_mut().zip(mrow).for_each(|(v, m)| *v *= m);
                        }
                    }
                });
                dz = next;
            }
        }
    }

    /// The gradient of the last [`step`](Self::step), burn's parameter order per layer
    /// (weight `[in, out]`, then bias).
    pub fn grad(&self) -> &[f32] {
        &self.p.grad
    }

    /// Writes the Adam state to `path`.
    pub fn save_adam(&self, path: &Path) -> std::io::Result<()> {
        self.p.save_adam(path)
    }

    /// Reads what `save_adam` wrote.
    pub fn load_adam(&mut self, path: &Path) -> Result<(), String> {
        self.p.load_adam(path)
    }
}

fn dims_of(a: &Actor) -> Result<Vec<usize>, String> {
    let mut dims = vec![a.hidden.first().ok_or("actor without hidden layers")?.weight.dims()[0]];
    for layer in a.hidden.iter().chain(std::iter::once(&a.head)) {
        let [i, o] = layer.weight.dims();
        if i != *dims.last().unwrap() || layer.bias.is_none() {
            return Err(format!("actor of unsupported structure for the fused path at {i}→{o}"));
        }
        dims.push(o);
    }
    Ok(dims)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::ActorConfig;
    use burn::tensor::Distribution;

    /// Every weight and bias gradient of the fused step within 2e-6 (of the largest magnitude)
    /// of burn autodiff's `grads` for the same actor.
    fn assert_grads_match(actor: &Actor, grads: &burn::tensor::Gradients, f: &FusedActor) {
        let layers = actor.hidden.iter().chain(std::iter::once(&actor.head));
        for (l, (layer, &(w, bias))) in layers.zip(&f.offsets).enumerate() {
            let gw = host(layer.weight.grad(grads).unwrap());
            let gb = host(layer.bias.as_ref().unwrap().grad(grads).unwrap());
            for (name, want, got) in [
                ("weight", &gw, &f.grad()[w..w + gw.len()]),
                ("bias", &gb, &f.grad()[bias..bias + gb.len()]),
            ] {
                let scale = want.iter().fold(0f32, |m, v| m.max(v.abs()));
                let diff = want.iter().zip(got).fold(0f32, |m, (a, b)| m.max((a - b).abs()));
                assert!(scale > 0.0 && diff <= 2e-6 * scale, "layer {l} {name}: {diff} vs {scale}");
            }
        }
    }

    /// One step's gradient of `L = Σ c·μ(obs)` equals burn autodiff's for every parameter
    /// (batch 150 leaves a partial row block, hidden 140 a partial column block), and the
    /// forward equals burn's.
    #[test]
    fn gradients_and_forward_match_burn() {
        let ad = Device::flex().autodiff();
        ad.seed(4);
        let actor = ActorConfig::new(9, 4).with_hidden(140).init(&ad);
        let plain = Device::flex();
        let (b, obs_dim) = (150, 9);
        let obs = host(Tensor::<2>::random([b, obs_dim], Distribution::Normal(0.0, 1.0), &plain));
        let c = host(Tensor::<2>::random([b, 4], Distribution::Normal(0.0, 1.0), &plain));
        let x = Tensor::<2>::from_data(TensorData::new(obs.clone(), [b, obs_dim]), &ad);
        let ct = Tensor::<2>::from_data(TensorData::new(c.clone(), [b, 4]), &ad);
        let mu = actor.forward(x);
        let want_mu = host(mu.clone().detach());
        let grads = (mu * ct).sum().backward();
        let mut f =
            FusedActor::from_modules(&actor, &actor, AdamHyper::with_epsilon(1e-8)).unwrap();
        let got_mu = f.forward(Params::Online, &obs, b);
        for (g, w) in got_mu.iter().zip(&want_mu) {
            assert!((g - w).abs() <= 1e-6, "{g} vs {w}");
        }
        f.step(&obs, &c, 0.0, 0.0);
        assert_grads_match(&actor, &grads, &f);
    }

    /// With dropout masks, the forward and every gradient equal burn autodiff's through
    /// `Actor::forward_with_masks` on the same masks (batch 150 and hidden 140 leave partial
    /// row and column blocks).
    #[test]
    fn masked_forward_and_gradients_match_burn() {
        let ad = Device::flex().autodiff();
        let actor = crate::rng::with_burn_rng(&ad, 4, || {
            ActorConfig::new(9, 4).with_hidden(140).with_dropout(0.5).init(&ad)
        });
        let (b, obs_dim) = (150, 9);
        let mut rng = crate::rng::stream_rng(2, crate::rng::Stream::Update, 0);
        let mut z = vec![0f32; b * (obs_dim + 4)];
        crate::rng::fill_normal(&mut rng, &mut z);
        let (obs, c) = z.split_at(b * obs_dim);
        let masks = crate::nets::dropout_mask_values(&mut rng, 0.5, b, 140, 3);
        let mt: Vec<Tensor<2>> =
            masks.iter().map(|m| crate::tensors::matrix(m, b, 140, &ad)).collect();
        let x = crate::tensors::matrix(obs, b, obs_dim, &ad);
        let mu = actor.forward_with_masks(x, &mt);
        let want_mu = host(mu.clone().detach());
        let grads = (mu * crate::tensors::matrix(c, b, 4, &ad)).sum().backward();
        let mut f =
            FusedActor::from_modules(&actor, &actor, AdamHyper::with_epsilon(1e-8)).unwrap();
        assert_eq!(f.dropout(), 0.5);
        let got_mu = f.forward_masked(Params::Online, obs, b, Some(&masks));
        for (g, w) in got_mu.iter().zip(&want_mu) {
            assert!((g - w).abs() <= 1e-6, "{g} vs {w}");
        }
        assert_ne!(got_mu, f.forward(Params::Target, obs, b), "the masks change μ");
        f.forward_masked(Params::Online, obs, b, Some(&masks));
        f.step(obs, c, 0.0, 0.0);
        assert_grads_match(&actor, &grads, &f);
    }

    /// The module round trip is exact and keeps the dropout probability.
    #[test]
    fn module_round_trip_keeps_dropout() {
        let plain = Device::flex();
        let actor = ActorConfig::new(5, 2).with_hidden(8).with_dropout(0.5).init(&plain);
        let f = FusedActor::from_modules(&actor, &actor, AdamHyper::with_epsilon(1e-8)).unwrap();
        let back = f.to_module(Params::Online, &plain);
        assert_eq!(back.dropout_prob(), 0.5);
        let again = FusedActor::from_modules(&back, &back, AdamHyper::with_epsilon(1e-8)).unwrap();
        assert_eq!(again.p.online, f.p.online);
    }
}
