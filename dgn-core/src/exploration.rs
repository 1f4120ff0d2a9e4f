//! The exploration action of paper eq. 1 / eq. 3: `aₜ = clamp(π_θ(sₜ) + εₜ, ±(1 − 1e-6))`, with
//! `ε` never clipped itself (`learned_cov.py:169-218`, `ibrl_utils.py:92-125`). What differs
//! between the methods is only where `ε` (or the action) comes from: each method's `act` in
//! [`crate::method`] builds it from these pieces.

use rand::Rng;

use crate::rng::fill_normal;
use crate::td3::ACTION_LIMIT;

/// Which source the action of a step came from (logged in `train.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseUsed {
    /// The isotropic Gaussian `N(0, σ²I)`.
    Gaussian,
    /// Data-Guided Noise `N(0, Σ_φ(s))`.
    Dgn,
    /// DGN shut off, isotropic noise instead.
    DgnShutOff,
    /// IBRL chose the RL actor's (noisy) action.
    IbrlRl,
    /// IBRL chose the BC policy's action.
    IbrlBc,
    /// The policy's own sample (IQL).
    Policy,
}

impl NoiseUsed {
    /// The `noise` column of `train.csv`.
    pub fn name(self) -> &'static str {
        match self {
            NoiseUsed::Gaussian => "gaussian",
            NoiseUsed::Dgn => "dgn",
            NoiseUsed::DgnShutOff => "dgn_off",
            NoiseUsed::IbrlRl | NoiseUsed::IbrlBc => "ibrl",
            NoiseUsed::Policy => "policy",
        }
    }
}

/// `clamp(μ + ε, ±(1 − 1e-6))`.
pub fn perturb(mu: &[f32], eps: &[f32]) -> Vec<f32> {
    let lim = ACTION_LIMIT as f32;
    mu.iter().zip(eps).map(|(m, e)| (m + e).clamp(-lim, lim)).collect()
}

/// `σ · z`, `z ~ N(0, I_d)`.
pub fn isotropic(std: f64, d: usize, rng: &mut impl Rng) -> Vec<f32> {
    let mut z = vec![0f32; d];
    fill_normal(rng, &mut z);
    z.iter_mut().for_each(|x| *x *= std as f32);
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_are_clamped_but_noise_is_not_clipped() {
        let a = perturb(&[0.5, -0.5, 0.0], &[2.0, -0.3, 0.25]);
        assert_eq!(a, vec![ACTION_LIMIT as f32, -0.8, 0.25]);
        assert!(a[0] < 1.0);
    }
}
