//! The exploration action of paper eq. 1 / eq. 3: `aₜ = clamp(π_θ(sₜ) + εₜ, ±(1 − 1e-6))`, with
//! `ε` never clipped itself (`learned_cov.py:169-218`, `ibrl_utils.py:92-125`). What differs
//! between the methods is only where `ε` comes from.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::dgn::{DataGuidedNoise, ShutOff};
use crate::rng::fill_normal;
use crate::td3::ACTION_LIMIT;

/// Where the exploration noise comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NoiseKind {
    /// `N(0, σ² I)` with a fixed σ (RLPD and every baseline; the fork's `BasicGaussian`).
    Gaussian,
    /// DGN: `N(0, Σ_φ(s))`, with the §3.4 shut-off to `N(0, σ_off² I)`.
    Dgn,
}

/// Which noise the next action used (logged in `train.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseUsed {
    Gaussian,
    Dgn,
    /// DGN shut off, isotropic noise instead.
    DgnShutOff,
}

/// `clamp(μ + ε, ±(1 − 1e-6))`.
pub fn perturb(mu: &[f32], eps: &[f32]) -> Vec<f32> {
    let lim = ACTION_LIMIT as f32;
    mu.iter().zip(eps).map(|(m, e)| (m + e).clamp(-lim, lim)).collect()
}

/// Draws `ε` for state `obs`: DGN's learned noise unless it is shut off, else `σ · N(0, I)`.
pub fn noise(
    dgn: Option<(&DataGuidedNoise, &ShutOff)>,
    gaussian_std: f64,
    obs: &[f32],
    action_dim: usize,
    rng: &mut impl Rng,
) -> (Vec<f32>, NoiseUsed) {
    match dgn {
        Some((model, shutoff)) if !shutoff.is_off() => (model.sample(obs, rng), NoiseUsed::Dgn),
        Some((model, _)) => {
            (isotropic(model.cfg.post_shutoff_std, action_dim, rng), NoiseUsed::DgnShutOff)
        }
        None => (isotropic(gaussian_std, action_dim, rng), NoiseUsed::Gaussian),
    }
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
    use crate::dgn::DgnConfig;

    #[test]
    fn actions_are_clamped_but_noise_is_not_clipped() {
        let a = perturb(&[0.5, -0.5, 0.0], &[2.0, -0.3, 0.25]);
        assert_eq!(a, vec![ACTION_LIMIT as f32, -0.8, 0.25]);
        assert!(a[0] < 1.0);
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
