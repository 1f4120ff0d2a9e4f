//! The critic ensemble's learner on flat buffers: a hand-written forward and backward of
//! [`CriticEnsemble`](crate::nets::CriticEnsemble) on `gemm`, with Adam and the Polyak target in
//! one pass ([`adam`]). With [`actor`] it is the default `td3.learner`; burn's autodiff path stays
//! the reference and the oracle of the tests here.
//!
//! Why by hand: at these sizes (batch 256, 5 members, 3×256 or 3×1024) burn 0.22's autodiff
//! spends as long on element-wise passes (LayerNorm is decomposed into ~9 ops) as on the GEMMs,
//! and its 3-D matmul and element-wise ops use one core. Here each layer is one parallel region
//! of tasks, each a (member, 128-row block) GEMM followed by its LayerNorm/ReLU rows while they are
//! in cache; the backward mirrors it. Task boundaries are fixed, not derived from the thread
//! count, and every GEMM is single-threaded, so results are the same on 1 or 2 threads.
//!
//! Per member `k`, with `x` the shared `[s, a]` input:
//!
//! ```text
//! forward   z_l = a_{l−1} W_lₖ (+ b_lₖ)    x̂_l = (z_l − μ)/√(σ² + ε)    a_l = relu(γ_l x̂_l + β_l)
//!           qₖ = a_L · w_headₖ + b_headₖ
//! backward  ∂a_L = ∂qₖ w_headₖᵀ                          ∂w_headₖ = a_Lᵀ ∂qₖ
//!           ∂y = ∂a·[a > 0]   ∂γ += ∂y x̂   ∂β += ∂y      ∂z = (γ∂y − mean(γ∂y) − x̂ mean(γ∂y x̂))/√(σ² + ε)
//!           ∂W_lₖ = a_{l−1}ᵀ ∂z_l                        ∂a_{l−1} = ∂z_l W_lₖᵀ
//! ```
//!
//! With LayerNorm on, the hidden biases are one scalar per member added to a whole row, which
//! the mean subtraction removes exactly: they are not added and their gradient is exactly 0.
//! (burn's autodiff gives them a rounding-noise gradient that Adam then normalises into steps of
//! size `lr`; neither changes any output.)
//!
//! Longer than 600 lines on purpose: the critic's forward, backward and their buffers are one
//! unit that reads top to bottom; the actor, Adam and the kernels have their own files.

pub mod actor;
pub mod adam;
pub mod kernels;

use std::path::Path;

use burn::module::Param;
use burn::nn::LayerNormConfig;
use burn::tensor::{Device, Tensor, TensorData};
use rayon::prelude::*;

use self::adam::{AdamHyper, TrainedParams};
use self::kernels::{
    axpy, bias_relu_row, dot_row, ln_relu_row, ln_relu_row_backward, matmul, relu_row_backward,
    scale_into, sum, SharedMut,
};
use crate::nets::{CriticEnsemble, EnsembleLinear};
use crate::tensors::host;

/// Batch rows per forward/backward task.
const ROWS: usize = 128;
/// Weight-gradient columns per task.
const COLS: usize = 128;

/// The ensemble's dimensions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Ensemble members.
    pub members: usize,
    /// `obs_dim + action_dim`.
    pub d_in: usize,
    /// Hidden width.
    pub hidden: usize,
    /// Hidden layers.
    pub layers: usize,
    /// LayerNorm after each hidden layer.
    pub layer_norm: bool,
}

impl Shape {
    fn d_in_of(&self, l: usize) -> usize {
        if l == 0 {
            self.d_in
        } else {
            self.hidden
        }
    }
}

/// Where each parameter tensor starts in the flat vector. The order is the module's:
/// per hidden layer `W [M, in, h]` and `b [M]`, then per LayerNorm `γ [h]`, `β [h]`, then the
/// head's `W [M, h]` and `b [M]`.
#[derive(Debug, Clone)]
struct Layout {
    w: Vec<usize>,
    b: Vec<usize>,
    gamma: Vec<usize>,
    beta: Vec<usize>,
    w_head: usize,
    b_head: usize,
    len: usize,
}

impl Layout {
    fn new(s: &Shape) -> Self {
        let (m, h) = (s.members, s.hidden);
        let mut at = 0;
        let mut take = |n: usize| {
            at += n;
            at - n
        };
        let mut w = Vec::new();
        let mut b = Vec::new();
        for l in 0..s.layers {
            w.push(take(m * s.d_in_of(l) * h));
            b.push(take(m));
        }
        let (mut gamma, mut beta) = (Vec::new(), Vec::new());
        if s.layer_norm {
            for _ in 0..s.layers {
                gamma.push(take(h));
                beta.push(take(h));
            }
        }
        let w_head = take(m * h);
        let b_head = take(m);
        Self { w, b, gamma, beta, w_head, b_head, len: at }
    }
}

/// Activations and gradients of the last forward, reused across calls.
#[derive(Debug, Default)]
struct Workspace {
    /// `x̂` with LayerNorm (`z` without), per layer `[slots, B, h]`.
    xhat: Vec<Vec<f32>>,
    /// Post-ReLU activations per layer, `[slots, B, h]`.
    act: Vec<Vec<f32>>,
    /// `1/√(σ² + ε)` per layer, `[slots, B]`.
    rstd: Vec<Vec<f32>>,
    /// `∂L/∂z` per layer, `[slots, B, h]`.
    dz: Vec<Vec<f32>>,
    /// `[slots, B]`.
    q: Vec<f32>,
    /// Per-task partial sums of `∂γ` and `∂β` (`[L, tasks, 2h]`) or of the hidden biases
    /// (`[L, tasks]`), and of the head weights (`[tasks, h]`), summed in task order afterwards.
    part: Vec<f32>,
    part_head: Vec<f32>,
}

impl Workspace {
    fn ensure(&mut self, s: &Shape, slots: usize, b: usize) {
        let n = slots * b * s.hidden;
        let grow = |v: &mut Vec<Vec<f32>>, n: usize| {
            v.resize_with(s.layers, Vec::new);
            v.iter_mut().for_each(|x| x.resize(n.max(x.len()), 0.0));
        };
        grow(&mut self.xhat, n);
        grow(&mut self.act, n);
        grow(&mut self.dz, n);
        grow(&mut self.rstd, slots * b);
        self.q.resize((slots * b).max(self.q.len()), 0.0);
    }
}

/// `(slot, first row, end row)` blocks of the batch for every slot.
fn row_tasks(slots: usize, b: usize) -> Vec<(usize, usize, usize)> {
    (0..slots).flat_map(|k| (0..b).step_by(ROWS).map(move |r| (k, r, (r + ROWS).min(b)))).collect()
}

/// What a backward pass computes besides `∂z`.
struct Want<'a> {
    /// Parameter gradients into this buffer (the layout's order).
    grad: Option<&'a mut [f32]>,
    /// `∂L/∂x[:, from..]` into this `[B, d_in − from]` buffer.
    input_from: Option<(usize, &'a mut [f32])>,
}

/// The critic ensemble, its Polyak target and its Adam state as flat buffers, trained by a
/// hand-written backward (see the module doc).
#[derive(Debug)]
pub struct FusedCritic {
    shape: Shape,
    layout: Layout,
    p: TrainedParams,
    ws: Workspace,
}

/// Which of the two parameter sets a forward uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Params {
    /// The online parameters.
    Online,
    /// The target parameters.
    Target,
}

/// Result of [`FusedCritic::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticStep {
    /// `mean_B Σ_k (Qₖ − y)²`.
    pub loss: f64,
    /// Mean online `Q(s, a)` over members and batch.
    pub q_mean: f64,
}

impl FusedCritic {
    /// Copies the parameters of `online` and `target` (same structure); Adam starts fresh.
    pub fn from_modules(
        online: &CriticEnsemble,
        target: &CriticEnsemble,
        hyper: AdamHyper,
    ) -> Result<Self, String> {
        let shape = shape_of(online)?;
        if shape_of(target)? != shape {
            return Err(format!(
                "critic target {:?} differs from the online critic {shape:?}",
                shape_of(target)?
            ));
        }
        let layout = Layout::new(&shape);
        let p = TrainedParams::new(flatten(online, &layout), flatten(target, &layout), hyper);
        Ok(Self { shape, layout, p, ws: Workspace::default() })
    }

    /// The ensemble's shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// Number of parameters (the module's [`num_params`](burn::module::Module::num_params)).
    pub fn num_params(&self) -> usize {
        self.layout.len
    }

    /// The online or target parameters as a burn module on `device`.
    pub fn to_module(&self, which: Params, device: &Device) -> CriticEnsemble {
        let theta = self.params(which);
        let (s, lay) = (&self.shape, &self.layout);
        let (m, h) = (s.members, s.hidden);
        let t3 = |off: usize, dims: [usize; 3]| {
            let n = dims.iter().product::<usize>();
            Param::from_tensor(Tensor::from_data(
                TensorData::new(theta[off..off + n].to_vec(), dims),
                device,
            ))
        };
        let t1 = |off: usize| {
            Param::from_tensor(Tensor::from_data(
                TensorData::new(theta[off..off + h].to_vec(), [h]),
                device,
            ))
        };
        CriticEnsemble {
            hidden: (0..s.layers)
                .map(|l| EnsembleLinear {
                    weight: t3(lay.w[l], [m, s.d_in_of(l), h]),
                    bias: t3(lay.b[l], [m, 1, 1]),
                })
                .collect(),
            norms: (0..lay.gamma.len())
                .map(|l| {
                    let mut norm = LayerNormConfig::new(h).init(device);
                    norm.gamma = t1(lay.gamma[l]);
                    norm.beta = Some(t1(lay.beta[l]));
                    norm
                })
                .collect(),
            head: EnsembleLinear {
                weight: t3(lay.w_head, [m, h, 1]),
                bias: t3(lay.b_head, [m, 1, 1]),
            },
        }
    }

    /// Replaces the target parameters (checkpoint load); the structure must match.
    pub fn set_target(&mut self, target: &CriticEnsemble) -> Result<(), String> {
        let shape = shape_of(target)?;
        if shape != self.shape {
            return Err(format!(
                "critic target {shape:?} differs from the online critic {:?}",
                self.shape
            ));
        }
        self.p.target = flatten(target, &self.layout);
        Ok(())
    }

    fn params(&self, which: Params) -> &[f32] {
        self.p.get(which)
    }

    /// `Qₖ(x)` for members `members` (in that order) of the chosen parameters, `[K, B]`
    /// row-major; `x` is `[B, d_in]`.
    pub fn q_values(&mut self, which: Params, members: &[usize], x: &[f32], b: usize) -> Vec<f32> {
        self.forward(which, members, x, b);
        self.ws.q[..members.len() * b].to_vec()
    }

    /// One critic step: the loss `mean_B Σ_k (Qₖ(x) − y)²` (`q_agent.py:469-473`), its gradient,
    /// Adam at `lr`, then the target moves `tau` toward the new parameters.
    pub fn update(&mut self, x: &[f32], y: &[f32], lr: f64, tau: f64) -> CriticStep {
        let step = self.loss_and_grad(x, y);
        self.p.step(lr, tau);
        step
    }

    /// The critic loss at the online parameters and its gradient, left in [`grad`](Self::grad).
    pub fn loss_and_grad(&mut self, x: &[f32], y: &[f32]) -> CriticStep {
        let b = y.len();
        let m = self.shape.members;
        let q = self.forward_online(x, b);
        let mut dq = vec![0f32; m * b];
        let mut loss = 0f64;
        for k in 0..m {
            for r in 0..b {
                let e = q[k * b + r] - y[r];
                loss += (e * e) as f64;
                dq[k * b + r] = 2.0 * e / b as f32;
            }
        }
        let q_mean = q.iter().map(|v| *v as f64).sum::<f64>() / (m * b) as f64;
        let mut grad = std::mem::take(&mut self.p.grad);
        self.backward(x, b, &dq, Want { grad: Some(&mut grad), input_from: None });
        self.p.grad = grad;
        CriticStep { loss: loss / b as f64, q_mean }
    }

    /// One Adam step (the target stays) on any loss of the online values: `loss_grad` maps
    /// `Q` (`[members, B]` of `x`) to `(L, ∂L/∂Q)`. IQL's expectile V and its TD Q use it.
    pub fn step_with(
        &mut self,
        x: &[f32],
        b: usize,
        lr: f64,
        loss_grad: impl FnOnce(&[f32]) -> (f64, Vec<f32>),
    ) -> f64 {
        let (loss, dq) = loss_grad(self.forward_online(x, b));
        let mut grad = std::mem::take(&mut self.p.grad);
        self.backward(x, b, &dq, Want { grad: Some(&mut grad), input_from: None });
        self.p.grad = grad;
        self.p.step_untargeted(lr);
        loss
    }

    /// `target ← (1−τ) target + τ online`, without an Adam step.
    pub fn polyak(&mut self, tau: f64) {
        self.p.polyak(tau);
    }

    /// The last [`loss_and_grad`](Self::loss_and_grad)'s gradient, in the parameter layout
    /// (see [`param_ranges`](Self::param_ranges)).
    pub fn grad(&self) -> &[f32] {
        &self.p.grad
    }

    /// `(name, range)` of every parameter tensor in the flat layout, in module order:
    /// `hidden.{l}.weight`, `hidden.{l}.bias`, `norms.{l}.gamma`, `norms.{l}.beta`,
    /// `head.weight`, `head.bias`.
    pub fn param_ranges(&self) -> Vec<(String, std::ops::Range<usize>)> {
        let (s, lay) = (&self.shape, &self.layout);
        let (m, h) = (s.members, s.hidden);
        let mut out = Vec::new();
        for l in 0..s.layers {
            out.push((format!("hidden.{l}.weight"), lay.w[l]..lay.w[l] + m * s.d_in_of(l) * h));
            out.push((format!("hidden.{l}.bias"), lay.b[l]..lay.b[l] + m));
        }
        for l in 0..lay.gamma.len() {
            out.push((format!("norms.{l}.gamma"), lay.gamma[l]..lay.gamma[l] + h));
            out.push((format!("norms.{l}.beta"), lay.beta[l]..lay.beta[l] + h));
        }
        out.push(("head.weight".into(), lay.w_head..lay.w_head + m * h));
        out.push(("head.bias".into(), lay.b_head..lay.b_head + m));
        out
    }

    /// TD3's actor objective through the online critic, parameters frozen:
    /// `L = −mean_B min_k Qₖ(x)`, returned with `∂L/∂x[:, from..]` (`[B, d_in − from]`; the
    /// action columns for `from = obs_dim`).
    pub fn min_q_loss_and_input_grad(
        &mut self,
        x: &[f32],
        b: usize,
        from: usize,
    ) -> (f64, Vec<f32>) {
        let m = self.shape.members;
        let q = self.forward_online(x, b);
        let mut dq = vec![0f32; m * b];
        let mut loss = 0f64;
        for r in 0..b {
            // The first minimum, as burn's `min_dim` takes it.
            let k = (1..m).fold(0, |best, k| if q[k * b + r] < q[best * b + r] { k } else { best });
            loss -= q[k * b + r] as f64;
            dq[k * b + r] = -1.0 / b as f32;
        }
        let mut dx = vec![0f32; b * (self.shape.d_in - from)];
        self.backward(x, b, &dq, Want { grad: None, input_from: Some((from, &mut dx)) });
        (loss / b as f64, dx)
    }

    /// Forward of every online member, as the backward needs it; returns `Q`, `[M, B]`.
    fn forward_online(&mut self, x: &[f32], b: usize) -> &[f32] {
        let all: Vec<usize> = (0..self.shape.members).collect();
        self.forward(Params::Online, &all, x, b);
        &self.ws.q[..all.len() * b]
    }

    /// Forward of `members` into the workspace (slot `i` holds member `members[i]`). Each task
    /// takes its (slot, 128-row) block through every layer before the next block, so the
    /// block's activations are still in cache for the layer above (a row's output depends on
    /// that row alone, so the order changes no bit).
    fn forward(&mut self, which: Params, members: &[usize], x: &[f32], b: usize) {
        let s = self.shape;
        assert_eq!(x.len(), b * s.d_in, "critic input is [batch, d_in]");
        assert!(members.iter().all(|&k| k < s.members));
        self.ws.ensure(&s, members.len(), b);
        let theta = self.p.get(which);
        let lay = &self.layout;
        let ws = &mut self.ws;
        let h = s.hidden;
        let tasks = row_tasks(members.len(), b);
        let q = SharedMut(ws.q.as_mut_ptr());
        let act: Vec<SharedMut> = ws.act.iter_mut().map(|v| SharedMut(v.as_mut_ptr())).collect();
        let xhat: Vec<SharedMut> = ws.xhat.iter_mut().map(|v| SharedMut(v.as_mut_ptr())).collect();
        let rstd: Vec<SharedMut> = ws.rstd.iter_mut().map(|v| SharedMut(v.as_mut_ptr())).collect();
        tasks.par_iter().for_each(|&(slot, r0, r1)| {
            let k = members[slot];
            let rows = r1 - r0;
            let off = (slot * b + r0) * h;
            for l in 0..s.layers {
                let d_in = s.d_in_of(l);
                let last = l + 1 == s.layers;
                // SAFETY: rows r0..r1 of slot `slot`, in every layer, belong to this task alone;
                // layer l − 1's rows were written by this task just before.
                unsafe {
                    let (inp, in_rs) = match l {
                        0 => (x[r0 * d_in..].as_ptr(), d_in),
                        _ => (act[l - 1].ptr().add(off).cast_const(), h),
                    };
                    let w = theta[lay.w[l] + k * d_in * h..].as_ptr();
                    let z = xhat[l].slice(off, rows * h);
                    matmul(rows, h, d_in, z.as_mut_ptr(), h, false, inp, in_rs, 1, w, h, 1);
                    let a = act[l].slice(off, rows * h);
                    let rs = rstd[l].slice(slot * b + r0, rows);
                    let qs = q.slice(slot * b + r0, rows);
                    for r in 0..rows {
                        let (zr, ar) = (&mut z[r * h..(r + 1) * h], &mut a[r * h..(r + 1) * h]);
                        if s.layer_norm {
                            let g = &theta[lay.gamma[l]..lay.gamma[l] + h];
                            let be = &theta[lay.beta[l]..lay.beta[l] + h];
                            rs[r] = ln_relu_row(zr, g, be, ar);
                        } else {
                            bias_relu_row(zr, theta[lay.b[l] + k], ar);
                        }
                        if last {
                            let wh = &theta[lay.w_head + k * h..lay.w_head + (k + 1) * h];
                            qs[r] = dot_row(ar, wh) + theta[lay.b_head + k];
                        }
                    }
                }
            }
        });
    }

    /// Backward of the last all-member forward of the online parameters, from `∂L/∂Q` (`dq`,
    /// `[M, B]`).
    fn backward(&mut self, x: &[f32], b: usize, dq: &[f32], want: Want) {
        let s = self.shape;
        let (m, h, nl) = (s.members, s.hidden, s.layers);
        let lay = &self.layout;
        let theta = &self.p.online;
        let ws = &mut self.ws;
        let tasks = row_tasks(m, b);
        let nt = tasks.len();
        // Partial sums: per layer and task 2h (∂γ, ∂β) with LayerNorm, else 1 (hidden bias).
        let per = if s.layer_norm { 2 * h } else { 1 };
        ws.part.clear();
        ws.part.resize(nl * nt * per, 0.0);
        ws.part_head.clear();
        ws.part_head.resize(nt * h, 0.0);
        let part = SharedMut(ws.part.as_mut_ptr());
        let part_head = SharedMut(ws.part_head.as_mut_ptr());
        let weights = want.grad.is_some();

        // The backward of layer l's rows of one task: `d` holds ∂a on entry, ∂z on exit.
        let row_backward = |l: usize, t: usize, d: &mut [f32], off: usize, row: usize| {
            let a = &ws.act[l][off..off + h];
            // SAFETY: the task's own partial-sum row.
            unsafe {
                if s.layer_norm {
                    let p = part.slice((l * nt + t) * per, per);
                    let (pg, pb) = p.split_at_mut(h);
                    let g = &theta[lay.gamma[l]..lay.gamma[l] + h];
                    let xh = &ws.xhat[l][off..off + h];
                    ln_relu_row_backward(d, a, xh, ws.rstd[l][row], g, pg, pb);
                } else {
                    *part.slice(l * nt + t, 1).first_mut().unwrap() += relu_row_backward(d, a);
                }
            }
        };

        let top = nl - 1;
        // ∂z buffers are only touched through these pointers until the backward ends.
        let dzp: Vec<SharedMut> = ws.dz.iter_mut().map(|v| SharedMut(v.as_mut_ptr())).collect();
        let dz_len = m * b * h;
        // 1. Per (member, row block), depth first: the head and the top layer's rows, then
        //    ∂a_{l−1} = ∂z_l W_lᵀ and layer l−1's rows, down to the first layer. A block's ∂z
        //    depends on its own rows alone, so it stays in cache from one layer to the next.
        tasks.par_iter().enumerate().for_each(|(t, &(k, r0, r1))| {
            let wh = &theta[lay.w_head + k * h..lay.w_head + (k + 1) * h];
            for r in r0..r1 {
                let off = (k * b + r) * h;
                let g = dq[k * b + r];
                // SAFETY: this task's rows and partial-sum row.
                unsafe {
                    let d = dzp[top].slice(off, h);
                    scale_into(d, g, wh);
                    if weights {
                        let ph = part_head.slice(t * h, h);
                        let a = &ws.act[top][off..off + h];
                        axpy(ph, g, a);
                    }
                    row_backward(top, t, d, off, k * b + r);
                }
            }
            let rows = r1 - r0;
            let off = (k * b + r0) * h;
            for l in (1..nl).rev() {
                let w = theta[lay.w[l] + k * h * h..].as_ptr();
                // SAFETY: rows r0..r1 of member k, in every layer, belong to this task alone.
                unsafe {
                    let above = dzp[l].ptr().add(off).cast_const();
                    let d = dzp[l - 1].slice(off, rows * h);
                    matmul(rows, h, h, d.as_mut_ptr(), h, false, above, h, 1, w, 1, h);
                    for r in 0..rows {
                        let d = &mut d[r * h..(r + 1) * h];
                        row_backward(l - 1, t, d, off + r * h, k * b + r0 + r);
                    }
                }
            }
        });

        // 2. Every weight gradient ∂W_l = a_{l−1}ᵀ ∂z_l, by (layer, member, column block).
        let grad = want.grad.map(|g| SharedMut(g.as_mut_ptr()));
        if let Some(grad) = grad {
            // SAFETY: every ∂z is complete and only read from here on.
            let dz: Vec<&[f32]> =
                dzp.iter().map(|p| unsafe { p.slice(0, dz_len) } as &[f32]).collect();
            let blocks: Vec<(usize, usize, usize)> = (0..nl)
                .flat_map(|l| {
                    (0..m).flat_map(move |k| (0..h).step_by(COLS).map(move |c| (l, k, c)))
                })
                .collect();
            blocks.par_iter().for_each(|&(l, k, c0)| {
                let d_in = s.d_in_of(l);
                let n = COLS.min(h - c0);
                let (inp, in_rs) = match l {
                    0 => (x, d_in),
                    _ => (&ws.act[l - 1][k * b * h..(k + 1) * b * h], h),
                };
                let dst = lay.w[l] + k * d_in * h + c0;
                // SAFETY: columns c0..c0+n of member k's ∂W_l belong to this task alone.
                unsafe {
                    let dst = grad.ptr().add(dst);
                    let rhs = dz[l][k * b * h + c0..].as_ptr();
                    matmul(d_in, n, b, dst, h, false, inp.as_ptr(), 1, in_rs, rhs, h, 1);
                }
            });
        }

        if let Some((from, dx)) = want.input_from {
            let n = s.d_in - from;
            assert_eq!(dx.len(), b * n);
            // SAFETY: as above.
            let dz0: &[f32] = unsafe { dzp[0].slice(0, dz_len) };
            let w0 = lay.w[0];
            dx.par_chunks_mut(ROWS * n).enumerate().for_each(|(c, out)| {
                let r0 = c * ROWS;
                let rows = out.len() / n;
                for k in 0..m {
                    let w = theta[w0 + k * s.d_in * h + from * h..].as_ptr();
                    let lhs = dz0[(k * b + r0) * h..].as_ptr();
                    // SAFETY: `out` is this task's own block of rows.
                    unsafe { matmul(rows, n, h, out.as_mut_ptr(), n, k > 0, lhs, h, 1, w, 1, h) };
                }
            });
        }

        if let Some(grad) = grad {
            // SAFETY: every parallel region above has ended.
            let grad = unsafe { std::slice::from_raw_parts_mut(grad.ptr(), lay.len) };
            let part = &ws.part;
            for l in 0..nl {
                let rows = |t: usize| &part[(l * nt + t) * per..(l * nt + t + 1) * per];
                if s.layer_norm {
                    let (g, be) = (lay.gamma[l], lay.beta[l]);
                    grad[g..g + h].fill(0.0);
                    grad[be..be + h].fill(0.0);
                    for t in 0..nt {
                        let p = rows(t);
                        grad[g..g + h].iter_mut().zip(&p[..h]).for_each(|(o, v)| *o += v);
                        grad[be..be + h].iter_mut().zip(&p[h..]).for_each(|(o, v)| *o += v);
                    }
                    // Cancelled by the mean subtraction (module doc).
                    grad[lay.b[l]..lay.b[l] + m].fill(0.0);
                } else {
                    grad[lay.b[l]..lay.b[l] + m].fill(0.0);
                    for (t, &(k, _, _)) in tasks.iter().enumerate() {
                        grad[lay.b[l] + k] += rows(t)[0];
                    }
                }
            }
            let wh = lay.w_head;
            grad[wh..wh + m * h].fill(0.0);
            for (t, &(k, _, _)) in tasks.iter().enumerate() {
                let p = &ws.part_head[t * h..(t + 1) * h];
                grad[wh + k * h..wh + (k + 1) * h].iter_mut().zip(p).for_each(|(o, v)| *o += v);
            }
            for k in 0..m {
                grad[lay.b_head + k] = sum(&dq[k * b..(k + 1) * b]);
            }
        }
    }

    /// Writes the Adam state (the parameters go to burn records via [`to_module`](Self::to_module)).
    pub fn save_adam(&self, path: &Path) -> std::io::Result<()> {
        self.p.save_adam(path)
    }

    /// Reads what [`save_adam`](Self::save_adam) wrote; the parameter count must match.
    pub fn load_adam(&mut self, path: &Path) -> Result<(), String> {
        self.p.load_adam(path)
    }
}

fn shape_of(c: &CriticEnsemble) -> Result<Shape, String> {
    let (m, d_in, h) = c.hidden.first().ok_or("critic without hidden layers")?.dims();
    let shape = Shape {
        members: m,
        d_in,
        hidden: h,
        layers: c.hidden.len(),
        layer_norm: !c.norms.is_empty(),
    };
    let ok = c.hidden.iter().enumerate().all(|(l, x)| x.dims() == (m, shape.d_in_of(l), h))
        && c.head.dims() == (m, h, 1)
        && (c.norms.is_empty() || c.norms.len() == c.hidden.len())
        && c.norms.iter().all(|n| n.gamma.dims() == [h] && n.beta.is_some());
    ok.then_some(shape)
        .ok_or_else(|| format!("critic of unsupported structure for the fused path ({shape:?})"))
}

fn flatten(c: &CriticEnsemble, lay: &Layout) -> Vec<f32> {
    let mut out = vec![0f32; lay.len];
    let mut put = |off: usize, v: Vec<f32>| out[off..off + v.len()].copy_from_slice(&v);
    let c = burn::module::Module::valid(c);
    for (l, layer) in c.hidden.iter().enumerate() {
        put(lay.w[l], host(layer.weight.val()));
        put(lay.b[l], host(layer.bias.val()));
    }
    for (l, norm) in c.norms.iter().enumerate() {
        put(lay.gamma[l], host(norm.gamma.val()));
        put(lay.beta[l], host(norm.beta.as_ref().expect("checked by shape_of").val()));
    }
    put(lay.w_head, host(c.head.weight.val()));
    put(lay.b_head, host(c.head.bias.val()));
    out
}

#[cfg(test)]
mod tests;
