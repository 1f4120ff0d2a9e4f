//! The learner of each method behind one type. RLPD, DGN and IBRL share TD3 (they differ in
//! exploration and, for IBRL, the bootstrap); RFT is TD3 plus a BC term; IQL is its own agent.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;
use rand::Rng;

use crate::exploration::Exploration;
use crate::iql::IqlAgent;
use crate::nets::NetsConfig;
use crate::replay::{Batch, EpisodeReplay};
use crate::rft::Rft;
use crate::rollout::EvalPolicy;
use crate::td3::{Td3Agent, UpdateStats};

/// A method's learner.
#[allow(clippy::large_enum_variant)] // one per run
pub enum Agent {
    Td3(Td3Agent),
    Rft(Rft),
    Iql(IqlAgent),
}

/// Scratch batches reused across updates.
#[derive(Default)]
pub struct Batches {
    pub main: Batch,
    pub bc: Batch,
}

/// What one update call reports (the means `train.csv` logs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AgentStats {
    pub update: UpdateStats,
    /// RFT's dynamic BC ratio.
    pub rft_ratio: Option<f64>,
    /// IQL's value loss.
    pub v_loss: Option<f64>,
}

impl Agent {
    pub fn td3(&self) -> Option<&Td3Agent> {
        match self {
            Agent::Td3(a) => Some(a),
            Agent::Rft(r) => Some(&r.td3),
            Agent::Iql(_) => None,
        }
    }

    pub fn td3_mut(&mut self) -> Option<&mut Td3Agent> {
        match self {
            Agent::Td3(a) => Some(a),
            Agent::Rft(r) => Some(&mut r.td3),
            Agent::Iql(_) => None,
        }
    }

    pub fn action_dim(&self) -> usize {
        match self.td3() {
            Some(a) => a.actor_eval().dims().1,
            None => match self {
                Agent::Iql(q) => q.policy().dims().1,
                _ => unreachable!(),
            },
        }
    }

    /// The deterministic action `μ(s)` (IQL: its tanh mean).
    pub fn act_mean(&self, obs: &[f32]) -> Vec<f32> {
        match self {
            Agent::Iql(q) => q.act(obs, None::<&mut rand::rngs::StdRng>),
            _ => self.td3().expect("TD3").act_mean(obs, 1),
        }
    }

    /// A sample of a stochastic policy (IQL); the mean for the deterministic ones.
    pub fn sample_action(&self, obs: &[f32], rng: &mut impl Rng) -> Vec<f32> {
        match self {
            Agent::Iql(q) => q.act(obs, Some(rng)),
            _ => self.act_mean(obs),
        }
    }

    /// One update call (every `update_every` env steps).
    pub fn update(
        &mut self,
        replay: &EpisodeReplay,
        demos: &EpisodeReplay,
        rng: &mut impl Rng,
        b: &mut Batches,
    ) -> AgentStats {
        match self {
            Agent::Td3(a) => {
                let mix = (a.cfg.mix_rate < 1.0).then_some(demos);
                AgentStats {
                    update: a.rl_train(replay, mix, rng, &mut b.main),
                    ..Default::default()
                }
            }
            Agent::Rft(r) => {
                let s = r.rl_train(replay, demos, rng, &mut b.main, &mut b.bc);
                AgentStats { update: s.update, rft_ratio: Some(s.ratio), v_loss: None }
            }
            Agent::Iql(q) => {
                b.main = replay.sample(rng, q.cfg.batch_size);
                let s = q.update(&b.main, rng);
                AgentStats {
                    update: UpdateStats {
                        critic_loss: s.q_loss,
                        actor_loss: s.actor_loss,
                        q_mean: s.q_mean,
                    },
                    rft_ratio: None,
                    v_loss: Some(s.v_loss),
                }
            }
        }
    }

    /// The evaluation policy under `exploration` (IBRL evaluates with its choice).
    pub fn eval_policy(&self, exploration: &Exploration) -> EvalPolicy {
        match (self, exploration) {
            (Agent::Iql(q), _) => EvalPolicy::GaussianMean(q.policy()),
            (a, Exploration::Ibrl { choice, .. }) => {
                let td3 = a.td3().expect("IBRL runs on TD3");
                EvalPolicy::Ibrl {
                    actor: td3.actor_eval().clone(),
                    choice: choice.clone(),
                    critic_target: td3.critic_target(),
                    subset: td3.cfg.target_subset,
                }
            }
            (a, _) => EvalPolicy::Mean(a.td3().expect("TD3").actor_eval().clone()),
        }
    }

    /// Writes every net, target and optimiser state into checkpoint directory `dir`.
    pub fn save(&self, dir: &Path) -> Result<(), String> {
        match self {
            Agent::Td3(a) => a.save_nets(dir),
            Agent::Rft(r) => {
                r.td3.save_nets(dir)?;
                r.reference
                    .clone()
                    .save_file(dir.join(RFT_REFERENCE))
                    .map_err(|e| format!("{RFT_REFERENCE}: {e}"))
            }
            Agent::Iql(q) => q.save(dir),
        }
    }

    /// Replaces this agent's state by what [`save`](Self::save) wrote in `dir`.
    pub fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String> {
        let load =
            |file: &str| ModuleRecord::load(dir.join(file)).map_err(|e| format!("{file}: {e}"));
        let load_td3 = |a: &mut Td3Agent| -> Result<(), String> {
            let actor = nets.actor.init(device).try_load_record(load("actor.bpk")?);
            let critic = nets.critic.init(device).try_load_record(load("critic.bpk")?);
            let bootstrap = a.bootstrap.clone();
            *a = Td3Agent::from_parts(
                a.cfg.clone(),
                actor.map_err(|e| format!("actor.bpk: {e}"))?,
                critic.map_err(|e| format!("critic.bpk: {e}"))?,
                device,
            );
            a.bootstrap = bootstrap;
            a.load_nets_state(dir, nets)
        };
        match self {
            Agent::Td3(a) => load_td3(a),
            Agent::Rft(r) => {
                load_td3(&mut r.td3)?;
                let plain = device.clone().inner();
                r.reference = nets
                    .actor
                    .init(&plain)
                    .try_load_record(load(RFT_REFERENCE)?)
                    .map_err(|e| format!("{RFT_REFERENCE}: {e}"))?;
                Ok(())
            }
            Agent::Iql(q) => {
                let (obs_dim, action_dim) = q.policy().dims();
                let hidden = nets.actor.hidden;
                *q = IqlAgent::load(q.cfg.clone(), obs_dim, action_dim, hidden, dir, device)?;
                Ok(())
            }
        }
    }
}

/// RFT's reference policy in a checkpoint.
const RFT_REFERENCE: &str = "rft_reference.bpk";
