//! IBRL (Hu et al. 2024) as the official code runs it on state tasks (`rl/q_agent.py:342-481`, `bc/bc_policy.py`): TD3 whose
//! rollout and bootstrap choose, per state, between the RL actor's action and a frozen BC
//! policy's, by the target critic.
//!
//! ```text
//! a_RL = μ(s) + N(0, 0.1²)  (rollout) or μ(s) (eval);   a_BC = π_BC(s)
//! K    = random 2 of the 5 target critics;  q_x = min_{j∈K} Q̄ⱼ(s, a_x)
//! p    = softmax(β · [q_RL, q_BC]),  β = 10;  a ~ p        (`_act_ibrl_soft`, q_agent.py:342-410)
//! bootstrap: the same soft choice at s' with a_RL' = μ̄(s') + clip(N(0, 0.1²), ±0.3) (dropout on),
//!            then y = R + γⁿ · min over a *second* random pair of Q̄(s', chosen)   (:442-461)
//! ```
//!
//! The choice is sampled at evaluation too (no greedy override in eval mode). `greedy = true`
//! is the `act_method: "ibrl"` variant: the argmax of the same pair of values.

use burn::tensor::Device;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::nets::choose_subset;
use crate::nets::Actor;

/// IBRL's settings (`q_agent.py:43`, `train_rl.py`; the BC policy's own training is
/// [`crate::bc::BcConfig`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IbrlConfig {
    /// Inverse temperature of the soft choice (`soft_ibrl_beta`).
    pub beta: f64,
    /// Argmax instead of sampling (`act_method: "ibrl"`; the state configs use `ibrl_soft`).
    pub greedy: bool,
    /// A finished `dgn train --algo bc` run directory to take the BC policy from; empty trains
    /// it first, inside this run's `bc/`, with the `[bc]` settings.
    pub bc_run: String,
    /// Also evaluate the greedy choice each round into `eval_greedy.csv` (the official
    /// `score/greedy_score`, `train_rl.py:506-510`); off by default, as it doubles the
    /// evaluation cost.
    pub greedy_eval: bool,
}

impl Default for IbrlConfig {
    fn default() -> Self {
        Self { beta: 10.0, greedy: false, bc_run: String::new(), greedy_eval: false }
    }
}

/// The frozen BC policy and the rule that chooses between its action and the actor's.
#[derive(Debug, Clone)]
pub struct IbrlChoice {
    /// `π_BC` on the plain device (eval mode: deterministic).
    pub bc: Actor,
    pub beta: f64,
    pub greedy: bool,
}

impl IbrlChoice {
    pub fn new(bc: Actor, cfg: &IbrlConfig) -> Self {
        Self { bc, beta: cfg.beta, greedy: cfg.greedy }
    }

    /// `π_BC(s)` for `n` host states.
    pub fn bc_actions(&self, obs: &[f32], n: usize, device: &Device) -> Vec<f32> {
        crate::bc::act(&self.bc, obs, n, device)
    }

    /// `P(BC) = softmax(β·[q_RL, q_BC])₂ = 1 / (1 + exp(β (q_RL − q_BC)))`.
    pub fn p_bc(&self, q_rl: f32, q_bc: f32) -> f64 {
        1.0 / (1.0 + (self.beta * (q_rl as f64 - q_bc as f64)).exp())
    }

    /// Per row, whether the BC action is chosen: one uniform draw per row (`u < P(BC)`), or the
    /// argmax without draws when greedy (ties go to the RL action, `argmax`'s first index).
    pub fn choose(&self, q_rl: &[f32], q_bc: &[f32], rng: &mut impl Rng) -> Vec<bool> {
        q_rl.iter()
            .zip(q_bc)
            .map(|(&r, &b)| if self.greedy { b > r } else { rng.random::<f64>() < self.p_bc(r, b) })
            .collect()
    }

    /// The rollout / evaluation action for one state: scores `a_rl` and `π_BC(s)` by the min
    /// over one random `subset` of the `members` target critics (`min_q(pair, actions)` for the two rows
    /// stacked), then chooses. Draws the pair, then the choice. Returns `(action, chose_bc)`.
    pub fn select(
        &self,
        obs: &[f32],
        a_rl: &[f32],
        (members, subset): (usize, usize),
        rng: &mut impl Rng,
        mut min_q: impl FnMut(&[i64], &[f32], &[f32]) -> Vec<f32>,
    ) -> (Vec<f32>, bool) {
        let a_bc = self.bc_actions(obs, 1, &Device::flex());
        let pair = choose_subset(rng, members, subset);
        let obs2: Vec<f32> = obs.iter().chain(obs).copied().collect();
        let acts: Vec<f32> = a_rl.iter().chain(&a_bc).copied().collect();
        let q = min_q(&pair, &obs2, &acts);
        let use_bc = self.choose(&q[..1], &q[1..], rng)[0];
        (if use_bc { a_bc } else { a_rl.to_vec() }, use_bc)
    }
}

/// Row `i` of `a_bc` where `use_bc[i]`, else of `a_rl` (`d` columns).
pub fn pick_rows(a_rl: &[f32], a_bc: &[f32], use_bc: &[bool], d: usize) -> Vec<f32> {
    a_rl.chunks_exact(d)
        .zip(a_bc.chunks_exact(d))
        .zip(use_bc)
        .flat_map(|((r, b), &u)| if u { b } else { r }.iter().copied())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::ActorConfig;
    use crate::rng::{stream_rng, Stream};

    fn choice(beta: f64, greedy: bool) -> IbrlChoice {
        let bc = ActorConfig::new(3, 2).with_hidden(8).init(&Device::flex());
        IbrlChoice { bc, beta, greedy }
    }

    /// `softmax(10·[q_RL, q_BC])` by hand: equal values give ½; q_BC − q_RL = 0.1 gives
    /// e¹/(1 + e¹) = 0.7311; the sampled frequency matches it.
    #[test]
    fn soft_choice_probabilities() {
        let c = choice(10.0, false);
        assert_eq!(c.p_bc(0.3, 0.3), 0.5);
        let e = 1f64.exp();
        assert!((c.p_bc(0.2, 0.3) - e / (1.0 + e)).abs() < 1e-6);
        assert!((c.p_bc(0.3, 0.2) - 1.0 / (1.0 + e)).abs() < 1e-6);
        assert!(c.p_bc(0.0, 50.0) == 1.0 && c.p_bc(50.0, 0.0) < 1e-200, "no overflow");
        let n = 20_000;
        let mut rng = stream_rng(1, Stream::Exploration, 0);
        let picks = c.choose(&vec![0.2; n], &vec![0.3; n], &mut rng);
        let f = picks.iter().filter(|b| **b).count() as f64 / n as f64;
        // 5 s.e. of a Bernoulli(0.731) mean over 20 000 draws: 5·√(0.197/20000) ≈ 0.0157.
        assert!((f - e / (1.0 + e)).abs() < 0.0157, "{f}");
        // The same draws decide by u < p, so replaying the stream reproduces the picks.
        let mut again = stream_rng(1, Stream::Exploration, 0);
        let u: Vec<bool> = (0..n).map(|_| again.random::<f64>() < e / (1.0 + e)).collect();
        assert_eq!(picks, u);
    }

    #[test]
    fn greedy_is_the_argmax_and_draws_nothing() {
        let c = choice(10.0, true);
        let mut rng = stream_rng(2, Stream::Exploration, 0);
        let before = stream_rng(2, Stream::Exploration, 0).random::<u64>();
        assert_eq!(c.choose(&[0.1, 0.5, 0.2], &[0.4, 0.1, 0.2], &mut rng), [true, false, false]);
        assert_eq!(rng.random::<u64>(), before);
    }

    #[test]
    fn rows_are_picked_per_state() {
        let a = pick_rows(&[1.0, 1.0, 2.0, 2.0], &[-1.0, -1.0, -2.0, -2.0], &[false, true], 2);
        assert_eq!(a, [1.0, 1.0, -2.0, -2.0]);
    }

    /// `select` draws the scoring pair, passes both actions stacked, and executes the chosen one.
    #[test]
    fn select_scores_both_actions_with_one_pair() {
        let c = choice(10.0, false);
        let dev = Device::flex();
        let obs = [0.1, -0.2, 0.3];
        let a_bc = c.bc_actions(&obs, 1, &dev);
        let mut seen = Vec::new();
        let mut rng = stream_rng(3, Stream::Exploration, 7);
        let (a, bc) = c.select(&obs, &[0.5, 0.5], (5, 2), &mut rng, |pair, o, acts| {
            seen.push((pair.to_vec(), o.to_vec(), acts.to_vec()));
            vec![0.0, 1.0] // BC far better: P(BC) = 1/(1+e^-10)
        });
        let mut replay = stream_rng(3, Stream::Exploration, 7);
        let pair = choose_subset(&mut replay, 5, 2);
        let u: f64 = replay.random();
        assert_eq!(seen.len(), 1);
        assert_eq!(seen[0].0, pair);
        assert_eq!(seen[0].1, [obs, obs].concat());
        assert_eq!(seen[0].2, [vec![0.5, 0.5], a_bc.clone()].concat());
        assert_eq!(bc, u < 1.0 / (1.0 + (-10f64).exp()));
        assert_eq!(a, if bc { a_bc } else { vec![0.5, 0.5] });
    }
}
