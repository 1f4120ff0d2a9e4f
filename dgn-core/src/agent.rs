//! The learner of each method behind one type. RLPD, DGN and IBRL share TD3 (they differ in
//! exploration and, for IBRL, the bootstrap); RFT is TD3 plus a BC term; IQL is its own agent.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;
use rand::Rng;

use crate::iql::IqlAgent;
use crate::nets::Actor;
use crate::nets::NetsConfig;
use crate::replay::{Batch, EpisodeReplay};
use crate::rft::Rft;
use crate::td3::{Td3Agent, Td3Nets, UpdateStats};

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
    /// The TD3 (or IQL) losses.
    pub update: UpdateStats,
    /// RFT's dynamic BC ratio.
    pub rft_ratio: Option<f64>,
    /// IQL's value loss.
    pub v_loss: Option<f64>,
    /// What `diag.csv` logs of the update: IQL's own numbers, RFT's clamped BC MSE.
    pub diag: UpdateDiag,
}

/// The per-update numbers only `diag.csv` reads ([`crate::diagnostics`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum UpdateDiag {
    /// TD3's methods, and averages over an episode.
    #[default]
    None,
    /// IQL's update, whole.
    Iql(crate::iql::IqlStats),
    /// RFT's BC term before its coefficients.
    Rft {
        /// `mean_B ‖clamp(μ(s)) − a‖²` on the BC batch.
        bc_mse: f64,
    },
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
        match self {
            Agent::Iql(q) => q.policy().dims().1,
            a => a.td3().expect("TD3").actor_eval().dims().1,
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
                AgentStats {
                    update: s.update,
                    rft_ratio: Some(s.ratio),
                    v_loss: None,
                    diag: UpdateDiag::Rft { bc_mse: s.bc_mse },
                }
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
                    diag: UpdateDiag::Iql(s),
                }
            }
        }
    }

    /// This agent with its learner on `device`, before any update (see [`Td3Agent::moved`]);
    /// RFT's reference policy stays on the host with the rollouts.
    pub fn moved(self, nets: &NetsConfig, device: &Device) -> Result<Agent, String> {
        Ok(match self {
            Agent::Td3(a) => Agent::Td3(a.moved(nets, device)?),
            Agent::Rft(mut r) => {
                r.td3 = r.td3.moved(nets, device)?;
                Agent::Rft(r)
            }
            Agent::Iql(q) => Agent::Iql(q.moved(nets.actor.hidden, device)?),
        })
    }

    /// Writes every net as one record (`nets.bpk`) and the optimiser states beside it into
    /// checkpoint directory `dir`.
    pub fn save(&self, dir: &Path) -> Result<(), String> {
        let file = dir.join(NETS_FILE);
        let err = |e: burn::store::RecordError| format!("{NETS_FILE}: {e}");
        match self {
            Agent::Td3(a) => {
                a.nets().save_file(file).map_err(err)?;
                a.save_optimizers(dir)
            }
            Agent::Rft(r) => {
                let nets = RftNets { td3: r.td3.nets(), reference: r.reference.clone() };
                nets.save_file(file).map_err(err)?;
                r.td3.save_optimizers(dir)
            }
            Agent::Iql(q) => q.save(dir),
        }
    }

    /// Replaces this agent's state by what [`save`](Self::save) wrote in `dir`.
    pub fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String> {
        let record =
            || ModuleRecord::load(dir.join(NETS_FILE)).map_err(|e| format!("{NETS_FILE}: {e}"));
        let shape = |e: burn::store::RecordError| format!("{NETS_FILE}: {e}");
        match self {
            Agent::Td3(a) => {
                let n =
                    Td3Nets::template(nets, device).try_load_record(record()?).map_err(shape)?;
                let bootstrap = a.bootstrap.clone();
                *a = Td3Agent::restore(a.cfg.clone(), n, dir, device)?;
                a.bootstrap = bootstrap;
                Ok(())
            }
            Agent::Rft(r) => {
                // The reference acts on demo batches beside the rollouts, on the host.
                let template = RftNets {
                    td3: Td3Nets::template(nets, device),
                    reference: nets.actor.init(&crate::device::host_device()),
                };
                let n = template.try_load_record(record()?).map_err(shape)?;
                r.td3 = Td3Agent::restore(r.td3.cfg.clone(), n.td3, dir, device)?;
                r.reference = n.reference;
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

/// RFT's nets in a checkpoint: TD3's and the reference policy.
#[derive(Module, Debug)]
pub struct RftNets {
    pub td3: Td3Nets,
    pub reference: Actor,
}

/// The checkpoint record of every method's nets.
const NETS_FILE: &str = "nets.bpk";
