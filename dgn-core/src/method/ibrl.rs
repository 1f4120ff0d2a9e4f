//! IBRL (Hu et al. 2024) as the official code runs it on state tasks: TD3 whose rollout and
//! bootstrap choose, per state, between the RL actor's action and a frozen BC policy's, by the
//! target critic (`_act_ibrl_soft`, `rl/q_agent.py:342-410`). The choice is `crate::ibrl`;
//! the BC policy is trained or loaded before the method is built (`train/bc.rs`).

use std::path::Path;

use burn::tensor::Device;
use rand::rngs::StdRng;

use super::{td3_base, Method};
use crate::config::TrainConfig;
use crate::error::TrainError;
use crate::exploration::{isotropic, perturb, NoiseUsed};
use crate::fused::Params;
use crate::ibrl::IbrlChoice;
use crate::nets::{Actor, NetsConfig};
use crate::replay::EpisodeReplay;
use crate::rollout::{EvalPolicy, WarmupPolicy};
use crate::td3::{Bootstrap, Td3Agent};
use crate::updates::{AgentStats, Batches};

pub(super) struct IbrlMethod {
    agent: Td3Agent,
    choice: IbrlChoice,
    /// σ of the RL actor's exploration noise.
    std: f64,
    /// `ibrl.greedy_eval`.
    greedy_eval: bool,
}

impl IbrlMethod {
    pub(super) fn new(cfg: &TrainConfig, nets: &NetsConfig, bc: Actor, device: &Device) -> Self {
        let mut agent = Td3Agent::new(cfg.td3.clone(), nets, device);
        let choice = IbrlChoice::new(bc, &cfg.ibrl);
        agent.bootstrap = Bootstrap::Ibrl(choice.clone());
        Self { agent, choice, std: cfg.exploration_std, greedy_eval: cfg.ibrl.greedy_eval }
    }
}

impl Method for IbrlMethod {
    fn moved(
        self: Box<Self>,
        nets: &NetsConfig,
        device: &Device,
    ) -> Result<Box<dyn Method>, String> {
        let Self { agent, choice, std, greedy_eval } = *self;
        Ok(Box::new(Self { agent: agent.moved(nets, device)?, choice, std, greedy_eval }))
    }

    /// The BC policy also acts in the warm-up episodes.
    fn pretrain(&mut self, _p: &mut dyn super::Pretraining) -> Result<WarmupPolicy, TrainError> {
        Ok(WarmupPolicy::Policy(EvalPolicy::Mean(self.choice.bc.clone())))
    }

    fn act(&mut self, obs: &[f32], rng: &mut StdRng) -> (Vec<f32>, NoiseUsed) {
        let d = td3_base::action_dim(&self.agent);
        let a_rl = perturb(&self.agent.act_mean(obs, 1), &isotropic(self.std, d, rng));
        let td3 = &mut self.agent;
        let (m, k) = (td3.critic.members(), td3.cfg.target_subset);
        let min_q =
            |pair: &[i64], o: &[f32], a: &[f32]| td3.min_q(Params::Target, pair, o, a, a.len() / d);
        let (a, bc) = self.choice.select(obs, &a_rl, (m, k), rng, min_q);
        (a, if bc { NoiseUsed::IbrlBc } else { NoiseUsed::IbrlRl })
    }

    fn logs_bc_share(&self) -> bool {
        true
    }

    fn update_every(&self) -> u64 {
        self.agent.cfg.update_every
    }

    fn update(
        &mut self,
        replay: &EpisodeReplay,
        demos: &EpisodeReplay,
        rng: &mut StdRng,
        b: &mut Batches,
    ) -> AgentStats {
        td3_base::update(&mut self.agent, replay, demos, rng, b)
    }

    /// The soft choice, sampled at evaluation too.
    fn eval_policy(&self) -> EvalPolicy {
        EvalPolicy::Ibrl {
            actor: self.agent.actor_eval().clone(),
            choice: self.choice.clone(),
            critic_target: self.agent.critic_target_host(),
            subset: self.agent.cfg.target_subset,
        }
    }

    /// The greedy choice (`score/greedy_score`, `train_rl.py:506-510`).
    fn greedy_eval_policy(&self, policy: &EvalPolicy) -> Option<EvalPolicy> {
        let mut greedy = policy.clone();
        match &mut greedy {
            EvalPolicy::Ibrl { choice, .. } if self.greedy_eval => choice.greedy = true,
            _ => return None,
        }
        Some(greedy)
    }

    fn evaluates_greedily(&self) -> bool {
        self.greedy_eval
    }

    fn save(&self, dir: &Path) -> Result<(), String> {
        td3_base::save(&self.agent, dir)
    }

    fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String> {
        td3_base::load(&mut self.agent, dir, nets, device)
    }
}
