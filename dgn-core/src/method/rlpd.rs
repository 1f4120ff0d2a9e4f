//! RLPD (Ball et al. 2023) as the DGN fork runs it: TD3 on a REDQ-style ensemble with 50/50
//! demo batches, exploring with isotropic Gaussian noise (the fork's `BasicGaussian`, σ = 0.1).

use std::path::Path;

use burn::tensor::Device;
use rand::rngs::StdRng;

use super::{td3_base, Method};
use crate::config::TrainConfig;
use crate::exploration::NoiseUsed;
use crate::nets::NetsConfig;
use crate::replay::EpisodeReplay;
use crate::rollout::EvalPolicy;
use crate::td3::Td3Agent;
use crate::updates::{AgentStats, Batches};

pub(super) struct RlpdMethod {
    agent: Td3Agent,
    /// σ of the exploration noise.
    std: f64,
}

impl RlpdMethod {
    pub(super) fn new(cfg: &TrainConfig, nets: &NetsConfig, device: &Device) -> Self {
        Self { agent: Td3Agent::new(cfg.td3.clone(), nets, device), std: cfg.exploration_std }
    }
}

impl Method for RlpdMethod {
    fn moved(
        self: Box<Self>,
        nets: &NetsConfig,
        device: &Device,
    ) -> Result<Box<dyn Method>, String> {
        Ok(Box::new(Self { agent: self.agent.moved(nets, device)?, std: self.std }))
    }

    fn act(&mut self, obs: &[f32], rng: &mut StdRng) -> (Vec<f32>, NoiseUsed) {
        (td3_base::gaussian_action(&self.agent, obs, self.std, rng), NoiseUsed::Gaussian)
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

    fn eval_policy(&self) -> EvalPolicy {
        td3_base::mean_policy(&self.agent)
    }

    fn save(&self, dir: &Path) -> Result<(), String> {
        td3_base::save(&self.agent, dir)
    }

    fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String> {
        td3_base::load(&mut self.agent, dir, nets, device)
    }
}
