//! The TD3 actor's learner on flat buffers: a hand-written forward and backward of
//! [`Actor`](crate::nets::Actor) (`[Linear → ReLU]×L → Linear → tanh`, dropout 0 as RLPD and DGN
//! run it) with Adam and the Polyak target in one pass. burn keeps the module: the agent rebuilds
//! its rollout copy from these buffers after each step.
//!
//! ```text
//! forward   a_l = relu(a_{l−1} W_l + b_l)        μ = tanh(a_L W_head + b_head)
//! backward  ∂u = ∂μ (1 − μ²)                      ∂W_head = a_Lᵀ ∂u    ∂b_head = Σ_B ∂u
//!           ∂z_l = ∂a_l·[a_l > 0]                 ∂W_l = a_{l−1}ᵀ ∂z_l  ∂b_l = Σ_B ∂z_l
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
}

impl FusedActor {
    /// Copies `online` and `target` (same structure); Adam starts fresh. Dropout must be off.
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
            dims,
            offsets,
            len,
        };
        f.p.online = f.flatten(online);
        f.p.target = f.flatten(target);
        Ok(f)
    }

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

    /// The online or target parameters as a burn module on `device` (dropout 0).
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
            dropout: DropoutConfig::new(0.0).init(),
            head: linear(n - 1),
        }
    }

    /// `μ(obs)` of the chosen parameters, `[B, action]`; an online forward keeps its activations
    /// for [`step`](Self::step).
    pub fn forward(&mut self, which: Params, obs: &[f32], b: usize) -> Vec<f32> {
        let d = &self.dims;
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
                for row in rows.chunks_exact_mut(o) {
                    for (v, b) in row.iter_mut().zip(bv) {
                        *v = if last { (*v + b).tanh() } else { (*v + b).max(0.0) };
                    }
                }
            });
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
                    for (r, a) in rows.chunks_exact_mut(i).zip(below[r0 * i..].chunks_exact(i)) {
                        relu_mask_row(r, a);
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

    pub fn save_adam(&self, path: &Path) -> std::io::Result<()> {
        self.p.save_adam(path)
    }

    pub fn load_adam(&mut self, path: &Path) -> Result<(), String> {
        self.p.load_adam(path)
    }
}

fn dims_of(a: &Actor) -> Result<Vec<usize>, String> {
    if a.dropout.prob != 0.0 {
        return Err(format!("the fused actor has no dropout (actor dropout {})", a.dropout.prob));
    }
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
        let layers = actor.hidden.iter().chain(std::iter::once(&actor.head));
        for (l, (layer, &(w, bias))) in layers.zip(&f.offsets).enumerate() {
            let gw = host(layer.weight.grad(&grads).unwrap());
            let gb = host(layer.bias.as_ref().unwrap().grad(&grads).unwrap());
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

    /// The module round trip is exact, and dropout is refused.
    #[test]
    fn module_round_trip_and_dropout_refused() {
        let plain = Device::flex();
        let actor = ActorConfig::new(5, 2).with_hidden(8).init(&plain);
        let f = FusedActor::from_modules(&actor, &actor, AdamHyper::with_epsilon(1e-8)).unwrap();
        let back = f.to_module(Params::Online, &plain);
        let again = FusedActor::from_modules(&back, &back, AdamHyper::with_epsilon(1e-8)).unwrap();
        assert_eq!(again.p.online, f.p.online);
        let dropped = ActorConfig::new(5, 2).with_hidden(8).with_dropout(0.5).init(&plain);
        let err = FusedActor::from_modules(&dropped, &dropped, AdamHyper::with_epsilon(1e-8));
        assert!(err.unwrap_err().contains("dropout"));
    }
}
