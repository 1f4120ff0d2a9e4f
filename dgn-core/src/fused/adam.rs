//! Adam and the Polyak target update in one pass over flat parameter buffers.
//!
//! burn-optim runs Adam as ~12 tensor ops per parameter tensor and `polyak::soft_update` as 3
//! more, each a pass over memory; here every element is read and written once. The arithmetic is
//! burn's, op for op (`burn-optim-0.22.1/src/optim/adam.rs:147-205`), so the fused and the burn
//! paths differ only where their gradients do:
//!
//! ```text
//! m ← β₁ m + (1−β₁) g            v ← β₂ v + (1−β₂) g²          t ← t + 1
//! θ ← θ − lr · m·(√(1−β₂ᵗ)/(1−β₁ᵗ)) / (√v + ε·√(1−β₂ᵗ))
//! θ̄ ← (1−τ) θ̄ + τ θ                                           (`ibrl_utils.py:55-57`)
//! ```

use std::io::{Read, Write};
use std::path::Path;

use rayon::prelude::*;

use super::Params;

/// Elements per rayon task: 128 KiB of each buffer, large enough to amortise scheduling.
const CHUNK: usize = 32 * 1024;

/// Adam's constants; burn's defaults for the betas, the run's ε (`Td3Config::adam_eps`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdamHyper {
    /// Adam β₁.
    pub beta_1: f32,
    /// Adam β₂.
    pub beta_2: f32,
    /// Adam ε.
    pub epsilon: f32,
}

impl AdamHyper {
    /// burn's `AdamConfig` betas (0.9, 0.999) with the given ε.
    pub fn with_epsilon(epsilon: f32) -> Self {
        Self { beta_1: 0.9, beta_2: 0.999, epsilon }
    }
}

/// Adam's moments and step count for one flat parameter vector.
#[derive(Debug, Clone, PartialEq)]
pub struct AdamState {
    /// Steps taken.
    pub step: u64,
    /// First moments.
    pub moment_1: Vec<f32>,
    /// Second moments.
    pub moment_2: Vec<f32>,
}

/// A net's parameters as flat buffers: the online values, their Polyak target, the last gradient
/// and Adam's state. The fused critic and actor each own one.
#[derive(Debug)]
pub struct TrainedParams {
    /// Online parameters, flat.
    pub online: Vec<f32>,
    /// Target (Polyak) parameters.
    pub target: Vec<f32>,
    /// Gradient buffer.
    pub grad: Vec<f32>,
    /// Adam state.
    pub adam: AdamState,
    /// Adam hyper-parameters.
    pub hyper: AdamHyper,
}

impl TrainedParams {
    /// Parameters with zero gradient and fresh Adam state.
    pub fn new(online: Vec<f32>, target: Vec<f32>, hyper: AdamHyper) -> Self {
        let n = online.len();
        assert_eq!(target.len(), n);
        Self { online, target, grad: vec![0.0; n], adam: AdamState::new(n), hyper }
    }

    /// The online or target parameters.
    pub fn get(&self, which: Params) -> &[f32] {
        match which {
            Params::Online => &self.online,
            Params::Target => &self.target,
        }
    }

    /// Adam along `grad` at `lr`, then the target moves `tau` toward the new values.
    pub fn step(&mut self, lr: f64, tau: f64) {
        let target = Some((self.target.as_mut_slice(), tau));
        adam_polyak_step(self.hyper, lr, &mut self.online, &self.grad, &mut self.adam, target);
    }

    /// Adam along `grad` at `lr`; the target stays.
    pub fn step_untargeted(&mut self, lr: f64) {
        adam_polyak_step(self.hyper, lr, &mut self.online, &self.grad, &mut self.adam, None);
    }

    /// `target ← (1−τ) target + τ online` alone (IQL moves its targets after all three steps).
    pub fn polyak(&mut self, tau: f64) {
        let (keep, take) = ((1.0 - tau) as f32, tau as f32);
        self.target
            .par_chunks_mut(CHUNK)
            .zip(self.online.par_chunks(CHUNK))
            .for_each(|(t, o)| polyak_chunk(t, o, keep, take));
    }

    /// Writes the Adam state (the parameters go to burn records).
    pub fn save_adam(&self, path: &Path) -> std::io::Result<()> {
        self.adam.save(path)
    }

    /// Reads what [`save_adam`](Self::save_adam) wrote; the parameter count must match.
    pub fn load_adam(&mut self, path: &Path) -> Result<(), String> {
        self.adam = AdamState::load(path, self.online.len())?;
        Ok(())
    }
}

/// File header of [`AdamState::save`], versioned.
const MAGIC: &[u8; 8] = b"DGNADAM1";

impl AdamState {
    /// Zero moments for `len` parameters.
    pub fn new(len: usize) -> Self {
        Self { step: 0, moment_1: vec![0.0; len], moment_2: vec![0.0; len] }
    }

    /// Writes the step count and both moments, little-endian, after a versioned header.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        w.write_all(MAGIC)?;
        w.write_all(&self.step.to_le_bytes())?;
        w.write_all(&(self.moment_1.len() as u64).to_le_bytes())?;
        for v in self.moment_1.iter().chain(&self.moment_2) {
            w.write_all(&v.to_le_bytes())?;
        }
        w.flush()
    }

    /// Reads what [`save`](Self::save) wrote, for `n` parameters.
    pub fn load(path: &Path, n: usize) -> Result<Self, String> {
        let name = path.display();
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|e| format!("{name}: {e}"))?;
        let head = MAGIC.len() + 16;
        if bytes.len() < head || &bytes[..MAGIC.len()] != MAGIC {
            return Err(format!(
                "{name}: not a fused-learner Adam state (expected header {MAGIC:?})"
            ));
        }
        let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap());
        let (step, len) = (u64_at(MAGIC.len()), u64_at(MAGIC.len() + 8) as usize);
        if len != n || bytes.len() != head + 8 * n {
            return Err(format!(
                "{name}: Adam state for {len} parameters ({} bytes), the net has {n}",
                bytes.len()
            ));
        }
        let floats: Vec<f32> = bytes[head..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        Ok(Self { step, moment_1: floats[..n].to_vec(), moment_2: floats[n..].to_vec() })
    }
}

/// One Adam step of `theta` along `grad`, then `target ← (1−τ) target + τ theta`; `tau = None`
/// skips the target.
pub fn adam_polyak_step(
    hyper: AdamHyper,
    lr: f64,
    theta: &mut [f32],
    grad: &[f32],
    state: &mut AdamState,
    target: Option<(&mut [f32], f64)>,
) {
    let n = theta.len();
    assert!(grad.len() == n && state.moment_1.len() == n && state.moment_2.len() == n);
    state.step += 1;
    let t = state.step.min(i32::MAX as u64) as i32;
    let AdamHyper { beta_1, beta_2, epsilon } = hyper;
    let bc2_sqrt = (1.0 - beta_2.powi(t)).sqrt();
    let factor = bc2_sqrt / (1.0 - beta_1.powi(t));
    let eps = epsilon * bc2_sqrt;
    let c = AdamConsts {
        beta_1,
        beta_2,
        f1: 1.0 - beta_1,
        f2: 1.0 - beta_2,
        factor,
        eps,
        lr: lr as f32,
    };
    let moments = state.moment_1.par_chunks_mut(CHUNK).zip(state.moment_2.par_chunks_mut(CHUNK));
    let work = theta.par_chunks_mut(CHUNK).zip(grad.par_chunks(CHUNK)).zip(moments);
    match target {
        Some((target, tau)) => {
            assert_eq!(target.len(), n);
            let (keep, take) = ((1.0 - tau) as f32, tau as f32);
            work.zip(target.par_chunks_mut(CHUNK)).for_each(|(((th, g), (m, v)), tg)| {
                adam_chunk(th, g, m, v, c);
                polyak_chunk(tg, th, keep, take);
            });
        }
        None => work.for_each(|((th, g), (m, v))| adam_chunk(th, g, m, v, c)),
    }
}

/// The per-step constants of [`adam_polyak_step`].
#[derive(Clone, Copy)]
struct AdamConsts {
    beta_1: f32,
    beta_2: f32,
    f1: f32,
    f2: f32,
    factor: f32,
    eps: f32,
    lr: f32,
}

crate::fused::kernels::simd_fn! {
    /// Adam on one chunk, burn's op order.
    fn adam_chunk(th: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], c: AdamConsts) {
        for (((th, g), m), v) in th.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
            *m = *m * c.beta_1 + *g * c.f1;
            *v = *v * c.beta_2 + (*g * *g) * c.f2;
            *th -= (*m * c.factor / (v.sqrt() + c.eps)) * c.lr;
        }
    }
}

crate::fused::kernels::simd_fn! {
    /// `target ← keep·target + take·online` on one chunk.
    fn polyak_chunk(target: &mut [f32], online: &[f32], keep: f32, take: f32) {
        for (t, o) in target.iter_mut().zip(online) {
            *t = *t * keep + *o * take;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::Param;
    use burn::optim::{AdamConfig, GradientsParams};
    use burn::tensor::{Device, Tensor, TensorData};

    #[derive(burn::module::Module, Debug)]
    struct One {
        w: Param<Tensor<1>>,
    }

    /// Three steps with changing gradients equal burn's own Adam to the last bit, and the
    /// target is the Polyak blend of the updated values.
    #[test]
    fn matches_burn_adam_bit_for_bit() {
        let dev = Device::flex().autodiff();
        let n = 70_001; // more than two rayon chunks
        let init: Vec<f32> = (0..n).map(|i| ((i * 37 % 101) as f32 - 50.0) / 40.0).collect();
        let mut module = One {
            w: Param::from_tensor(Tensor::from_data(TensorData::new(init.clone(), [n]), &dev)),
        };
        let cfg = AdamConfig::new().with_epsilon(1e-8);
        let mut opt = cfg.init();
        let mut theta = init.clone();
        let mut target = init.clone();
        let mut state = AdamState::new(n);
        for step in 0..3 {
            let g: Vec<f32> =
                (0..n).map(|i| ((i * 13 + step * 7) % 29) as f32 / 29.0 - 0.4).collect();
            let gt = Tensor::<1>::from_data(TensorData::new(g.clone(), [n]), &dev);
            let loss = (module.w.val() * gt.detach()).sum();
            let grads = GradientsParams::from_grads(loss.backward(), &module);
            module = opt.step(1e-3, module, grads);
            let before = target.clone();
            adam_polyak_step(
                AdamHyper::with_epsilon(1e-8),
                1e-3,
                &mut theta,
                &g,
                &mut state,
                Some((&mut target, 0.01)),
            );
            let burn_theta = module.w.val().into_data().try_into_vec::<f32>().unwrap();
            assert_eq!(theta, burn_theta, "step {step}");
            for i in (0..n).step_by(997) {
                assert_eq!(target[i], before[i] * 0.99 + theta[i] * 0.01);
            }
        }
        assert_eq!(state.step, 3);
    }
}
