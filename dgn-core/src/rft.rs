//! RFT: TD3 fine-tuning of a BC-pretrained actor with a BC term in the actor loss, as the
//! official state configs run it (`*_state_rft.yaml`, `q_agent.py:509-592`,
//! `train_rl.py:550-576`).
//!
//! ```text
//! pretrain: 5 × 10 000 actor-only steps of mean_B ‖clamp(μ(s)) − a‖² on the demos
//!           (actor Adam; the target actor is not moved)
//! RL:       TD3 (mix_rl_rate 1), with the actor loss
//!           L_π = −mean_B min₅ Q(s, ã) + 0.1 · ratio · mean_{B'} ‖clamp(μ(s')) − a'‖²
//!           ratio = mean_{s'∈B'} [ min₂ Q(s', μ_ref(s')) > min₂ Q(s', μ(s')) ]
//! ```
//!
//! `B'` is a separate batch of 256 demo transitions. The reference policy is a copy of the agent
//! taken in `Workspace.__init__` *before* `pretrain_policy()` runs (`train_rl.py:198-200` vs
//! `:618-624`), so for the state configs it is the randomly initialised actor:
//! [`RftReference::Init`], the default. [`RftReference::Pretrained`] is what upstream's pixel
//! RFT does.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::fused::Params;
use crate::nets::choose_subset;
use crate::nets::Actor;
use crate::replay::{Batch, EpisodeReplay};
use crate::td3::{BcTerm, Td3Agent, UpdateStats};
use crate::tensors::{host, matrix};

/// Which policy the dynamic ratio compares the actor with.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RftReference {
    /// The actor at initialisation (the official state configs' behaviour).
    #[default]
    Init,
    /// The actor after BC pretraining.
    Pretrained,
}

/// RFT's settings with the official values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RftConfig {
    /// Pretraining epochs (`pretrain_num_epoch`), each followed by an evaluation.
    pub pretrain_epochs: usize,
    /// Gradient steps per pretraining epoch (`pretrain_epoch_len`).
    pub pretrain_epoch_len: usize,
    /// `bc_loss_coef`.
    pub bc_coef: f64,
    /// `bc_loss_dynamic`: weight the BC term by the ratio; off uses ratio 1.
    pub dynamic_ratio: bool,
    /// Which policy the BC ratio compares with.
    pub reference: RftReference,
}

impl Default for RftConfig {
    fn default() -> Self {
        Self {
            pretrain_epochs: 5,
            pretrain_epoch_len: 10_000,
            bc_coef: 0.1,
            dynamic_ratio: true,
            reference: RftReference::Init,
        }
    }
}

/// `mean_i [q_ref_i > q_cur_i]`: the share of demo states where the reference policy's action
/// looks better than the actor's, so the BC pull fades as the actor overtakes it.
pub fn dynamic_ratio(q_ref: &[f32], q_cur: &[f32]) -> f64 {
    let n = q_ref.len().max(1) as f64;
    q_ref.iter().zip(q_cur).filter(|(r, c)| r > c).count() as f64 / n
}

/// The RFT agent: TD3 plus the reference policy of its BC term.
pub struct Rft {
    pub td3: Td3Agent,
    pub cfg: RftConfig,
    /// `μ_ref` on the host ([`crate::device::host_device`]).
    pub reference: Actor,
}

/// Statistics of one RFT `rl_train` call.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RftStats {
    pub update: UpdateStats,
    pub ratio: f64,
    /// `mean_B ‖clamp(μ(s)) − a‖²` on the BC batch before the actor step: the BC term is
    /// `bc_coef · ratio · bc_mse` (`diag.csv`).
    pub bc_mse: f64,
}

impl Rft {
    /// Around a fresh TD3 agent, whose current actor becomes the reference under
    /// [`RftReference::Init`] (call [`set_reference_to_actor`](Self::set_reference_to_actor)
    /// after pretraining for `Pretrained`).
    pub fn new(td3: Td3Agent, cfg: RftConfig) -> Self {
        let reference = td3.actor_eval().clone();
        Self { td3, cfg, reference }
    }

    pub fn set_reference_to_actor(&mut self) {
        self.reference = self.td3.actor_eval().clone();
    }

    /// One pretraining step on a demo batch; the target actor stays at its initial copy.
    pub fn pretrain_step(&mut self, b: &Batch) -> f64 {
        self.td3.pretrain_actor_step(&b.obs, &b.actions, b.size)
    }

    /// The ratio on demo batch `bc`, given the actor's mean actions `a_cur` on it (`rl_train`
    /// needs them for the BC MSE too): draws one critic pair for the reference's actions and a
    /// second for the actor's (two `forward_k` calls, `q_agent.py:556-583`).
    pub fn ratio(&mut self, bc: &Batch, a_cur: &[f32], rng: &mut impl Rng) -> f64 {
        if !self.cfg.dynamic_ratio {
            return 1.0;
        }
        let n = bc.size;
        let (od, _) = self.reference.dims();
        let a_ref =
            host(self.reference.forward(matrix(&bc.obs, n, od, &crate::device::host_device())));
        let (m, k) = (self.td3.critic.members(), self.td3.cfg.target_subset);
        let p1 = choose_subset(rng, m, k);
        let q_ref = self.td3.min_q(Params::Online, &p1, &bc.obs, &a_ref, n);
        let p2 = choose_subset(rng, m, k);
        let q_cur = self.td3.min_q(Params::Online, &p2, &bc.obs, a_cur, n);
        dynamic_ratio(&q_ref, &q_cur)
    }

    /// One `rl_train` call: the TD3 critic steps, then a BC batch from `demos`, the ratio, and the
    /// actor step with the BC term.
    pub fn rl_train(
        &mut self,
        replay: &EpisodeReplay,
        demos: &EpisodeReplay,
        rng: &mut impl Rng,
        batch: &mut Batch,
        bc: &mut Batch,
    ) -> RftStats {
        let mut update = self.td3.critic_updates(replay, None, rng, batch);
        *bc = demos.sample(rng, self.td3.cfg.batch_size);
        // One forward of the actor on the BC batch serves the ratio and the logged BC MSE.
        let mu = self.td3.act_mean(&bc.obs, bc.size);
        let ratio = self.ratio(bc, &mu, rng);
        let bc_mse = crate::td3::bc_mse_grad(&mu, &bc.actions, bc.size).0;
        let term = BcTerm {
            obs: &bc.obs,
            actions: &bc.actions,
            rows: bc.size,
            coef: self.cfg.bc_coef * ratio,
        };
        update.actor_loss = self.td3.update_actor_with(batch, rng, Some(term));
        RftStats { update, ratio, bc_mse }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::NetsConfig;
    use crate::rng::{stream_rng, with_burn_rng, Stream};
    use crate::td3::{Learner, Td3Config};
    use crate::trajectory::Trajectory;
    use burn::tensor::Device;
    use rand::RngExt;

    fn rft(learner: Learner) -> Rft {
        let dev = Device::flex().autodiff();
        let mut nets = NetsConfig::cpu(4, 2);
        nets.actor.hidden = 16;
        nets.critic.hidden = 16;
        let cfg = Td3Config { learner, actor_lr: 3e-3, ..Default::default() };
        let td3 = with_burn_rng(&dev, 9, || Td3Agent::new(cfg, &nets, &dev));
        Rft::new(td3, RftConfig::default())
    }

    fn demo_replay() -> EpisodeReplay {
        let mut r = EpisodeReplay::new(Default::default());
        let mut rng = stream_rng(7, Stream::WarmUp, 0);
        for _ in 0..3 {
            let mut t = Trajectory::new(4, 2);
            for i in 0..20 {
                let s: Vec<f32> = (0..4).map(|_| rng.random_range(-1.0..1.0)).collect();
                t.push(&s, &[0.6 * s[0], -0.5 * s[1]], (i == 19) as u8 as f32);
            }
            r.add(t);
        }
        r
    }

    #[test]
    fn ratio_is_the_share_of_states_where_the_reference_wins() {
        assert_eq!(dynamic_ratio(&[1.0, 0.0, 2.0, 5.0], &[0.5, 0.0, 3.0, 1.0]), 0.5);
        assert_eq!(dynamic_ratio(&[0.0; 3], &[0.0; 3]), 0.0, "ties are not wins");
    }

    /// The ratio from the agent equals the hand computation from the same draws: pair 1 scores
    /// the reference's actions, pair 2 the actor's.
    #[test]
    fn agent_ratio_replays_by_hand() {
        let mut a = rft(Learner::Fused);
        let demos = demo_replay();
        // Move the actor away from the reference so the two differ.
        for k in 0..20 {
            let b = demos.sample(&mut stream_rng(1, Stream::Update, k), 32);
            a.pretrain_step(&b);
        }
        let bc = demos.sample(&mut stream_rng(2, Stream::Update, 0), 32);
        let mu = a.td3.act_mean(&bc.obs, bc.size);
        let r = a.ratio(&bc, &mu, &mut stream_rng(3, Stream::Update, 0));
        let mut rng = stream_rng(3, Stream::Update, 0);
        let plain = Device::flex();
        let q = a.td3.critic_online();
        let qmin = |pair: &[i64], act: &[f32]| -> Vec<f32> {
            let v = host(q.forward(matrix(&bc.obs, 32, 4, &plain), matrix(act, 32, 2, &plain)));
            (0..32)
                .map(|i| v[pair[0] as usize * 32 + i].min(v[pair[1] as usize * 32 + i]))
                .collect()
        };
        let a_ref = host(a.reference.forward(matrix(&bc.obs, 32, 4, &plain)));
        let a_cur = a.td3.act_mean(&bc.obs, 32);
        let p1 = choose_subset(&mut rng, 5, 2);
        let p2 = choose_subset(&mut rng, 5, 2);
        let want = dynamic_ratio(&qmin(&p1, &a_ref), &qmin(&p2, &a_cur));
        assert!((r - want).abs() < 1e-12, "{r} vs {want}");
    }

    /// Pretraining fits the demos and leaves the target actor bit-for-bit where it was, on
    /// both learners; the reference stays the initial actor.
    #[test]
    fn pretraining_does_not_move_the_target_actor() {
        for learner in [Learner::Fused, Learner::Burn] {
            let mut a = rft(learner);
            let demos = demo_replay();
            let probe = demos.sample(&mut stream_rng(5, Stream::Update, 0), 16);
            let plain = Device::flex();
            let x = || matrix(&probe.obs, 16, 4, &plain);
            let target_before = host(a.td3.actor_target().forward(x()));
            let ref_before = host(a.reference.forward(x()));
            let mut first = None;
            let mut last = 0.0;
            for k in 0..200 {
                let b = demos.sample(&mut stream_rng(1, Stream::Update, k), 32);
                last = a.pretrain_step(&b);
                first.get_or_insert(last);
            }
            assert!(last < 0.2 * first.unwrap(), "{learner:?}: BC loss {first:?} → {last}");
            assert_eq!(host(a.td3.actor_target().forward(x())), target_before, "{learner:?}");
            assert_eq!(host(a.reference.forward(x())), ref_before, "{learner:?}");
            assert_ne!(a.td3.act_mean(&probe.obs, 16), target_before);
            a.set_reference_to_actor();
            assert_eq!(host(a.reference.forward(x())), a.td3.act_mean(&probe.obs, 16));
        }
    }

    /// With the BC term the actor step moves μ toward the demo actions more than without it,
    /// and both learners agree on the loss.
    #[test]
    fn bc_term_pulls_the_actor_toward_the_demos_on_both_learners() {
        let demos = demo_replay();
        let batch = demos.sample(&mut stream_rng(8, Stream::Update, 0), 32);
        let bc = demos.sample(&mut stream_rng(8, Stream::Update, 1), 32);
        let mse = |a: &Rft| {
            let mu = a.td3.act_mean(&bc.obs, 32);
            mu.iter().zip(&bc.actions).map(|(m, x)| ((m - x) as f64).powi(2)).sum::<f64>()
        };
        let mut losses = Vec::new();
        for learner in [Learner::Fused, Learner::Burn] {
            let (mut with, mut without) = (rft(learner), rft(learner));
            for k in 0..30 {
                let term = BcTerm { obs: &bc.obs, actions: &bc.actions, rows: 32, coef: 5.0 };
                let l = with.td3.update_actor_with(
                    &batch,
                    &mut stream_rng(2, Stream::Update, k),
                    Some(term),
                );
                without.td3.update_actor(&batch, &mut stream_rng(2, Stream::Update, k));
                if k == 0 {
                    losses.push(l);
                }
            }
            assert!(
                mse(&with) < 0.5 * mse(&without),
                "{learner:?}: {} vs {}",
                mse(&with),
                mse(&without)
            );
        }
        assert!((losses[0] - losses[1]).abs() < 1e-4 * losses[1].abs().max(1.0), "{losses:?}");
    }
}
