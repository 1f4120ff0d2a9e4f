//! The exploration action of paper eq. 1 / eq. 3: `aₜ = clamp(π_θ(sₜ) + εₜ, ±(1 − 1e-6))`, with
//! `ε` never clipped itself (`learned_cov.py:169-218`, `ibrl_utils.py:92-125`). What differs
//! between the methods is only where the action comes from: one [`Exploration`] value, built
//! from the config.

use rand::Rng;

use crate::agent::Agent;
use crate::dgn::{DataGuidedNoise, RefitStats, ShutOff};
use crate::fused::Params;
use crate::ibrl::IbrlChoice;
use crate::rng::fill_normal;
use crate::rollout::EvalPolicy;
use crate::td3::ACTION_LIMIT;

/// How a training step picks its action.
#[allow(clippy::large_enum_variant)] // one per run
pub enum Exploration {
    /// `μ(s) + σ·N(0, I)` (RLPD, RFT; the fork's `BasicGaussian`, σ = 0.1).
    Gaussian { std: f64 },
    /// DGN: `μ(s) + N(0, Σ_φ(s))`, refit every `update_every` steps, shut off to
    /// `N(0, σ_off² I)` while the last 10 training episodes succeed ≥ 50 % (§3.4).
    Dgn(Box<DataGuidedNoise>),
    /// IBRL: the soft choice between `μ(s) + σ·N(0, I)` and `π_BC(s)` by the target critic.
    Ibrl { choice: IbrlChoice, std: f64 },
    /// IQL: a sample of its own Gaussian policy.
    Policy,
}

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

impl Exploration {
    /// The action for `obs`. `shutoff` is the run's window of training successes.
    pub fn act(
        &self,
        agent: &mut Agent,
        obs: &[f32],
        shutoff: &ShutOff,
        rng: &mut impl Rng,
    ) -> (Vec<f32>, NoiseUsed) {
        let d = agent.action_dim();
        match self {
            Exploration::Gaussian { std } => {
                (perturb(&agent.act_mean(obs), &isotropic(*std, d, rng)), NoiseUsed::Gaussian)
            }
            Exploration::Dgn(model) if !shutoff.is_off() => {
                (perturb(&agent.act_mean(obs), &model.sample(obs, rng)), NoiseUsed::Dgn)
            }
            Exploration::Dgn(model) => {
                let eps = isotropic(model.cfg.post_shutoff_std, d, rng);
                (perturb(&agent.act_mean(obs), &eps), NoiseUsed::DgnShutOff)
            }
            Exploration::Ibrl { choice, std } => {
                let a_rl = perturb(&agent.act_mean(obs), &isotropic(*std, d, rng));
                let td3 = agent.td3_mut().expect("IBRL runs on the TD3 agent");
                let (m, k) = (td3.critic.members(), td3.cfg.target_subset);
                let min_q = |pair: &[i64], o: &[f32], a: &[f32]| {
                    td3.min_q(Params::Target, pair, o, a, a.len() / d)
                };
                let (a, bc) = choice.select(obs, &a_rl, (m, k), rng, min_q);
                (a, if bc { NoiseUsed::IbrlBc } else { NoiseUsed::IbrlRl })
            }
            Exploration::Policy => (agent.sample_action(obs, rng), NoiseUsed::Policy),
        }
    }

    /// DGN's eq. 2 refit against the current actor, every `update_every` env steps from step
    /// 0; `None` for the other methods and the steps between. `rng` shuffles; `seed` seeds the
    /// dropout masks.
    pub fn maybe_refit(
        &mut self,
        agent: &Agent,
        step: u64,
        rng: &mut impl Rng,
        seed: u64,
    ) -> Option<RefitStats> {
        let Exploration::Dgn(model) = self else { return None };
        if !step.is_multiple_of(model.cfg.update_every) {
            return None;
        }
        let actor = agent.td3().expect("DGN runs on the TD3 agent").actor_eval();
        let device = model.device().clone();
        Some(crate::rng::with_burn_rng(&device, seed, || model.refit(actor, rng)))
    }

    /// The evaluation policy of `agent` under this exploration (IBRL evaluates with its
    /// choice), on the host.
    pub fn eval_policy(&self, agent: &Agent) -> EvalPolicy {
        match (agent, self) {
            (Agent::Iql(q), _) => EvalPolicy::GaussianMean(q.policy()),
            (a, Exploration::Ibrl { choice, .. }) => {
                let td3 = a.td3().expect("IBRL runs on TD3");
                EvalPolicy::Ibrl {
                    actor: td3.actor_eval().clone(),
                    choice: choice.clone(),
                    critic_target: td3.critic_target_host(),
                    subset: td3.cfg.target_subset,
                }
            }
            (a, _) => EvalPolicy::Mean(a.td3().expect("TD3").actor_eval().clone()),
        }
    }

    /// The DGN model, if this is DGN.
    pub fn dgn(&self) -> Option<&DataGuidedNoise> {
        match self {
            Exploration::Dgn(m) => Some(m),
            _ => None,
        }
    }

    pub fn dgn_mut(&mut self) -> Option<&mut DataGuidedNoise> {
        match self {
            Exploration::Dgn(m) => Some(m),
            _ => None,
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
