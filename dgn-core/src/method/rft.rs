//! RFT as the DGN fork runs it: TD3 from a BC-pretrained actor, with a ratio-weighted BC term
//! in the actor loss (`rl/q_agent.py:509-592`, `train_rl.py:550-576`). The learner is
//! `crate::rft`; this file is its pretraining and what it adds to the loop.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;
use rand::rngs::StdRng;

use super::{td3_base, Method, Pretraining, NETS_FILE};
use crate::config::TrainConfig;
use crate::diagnostics::rft_update_stats;
use crate::error::TrainError;
use crate::exploration::NoiseUsed;
use crate::nets::{Actor, NetsConfig};
use crate::replay::EpisodeReplay;
use crate::rft::{Rft, RftReference};
use crate::rng::{stream_rng, Stream};
use crate::rollout::{EvalPolicy, WarmupPolicy};
use crate::td3::{Td3Agent, Td3Nets};
use crate::updates::{AgentStats, Batches, UpdateDiag};

pub(super) struct RftMethod {
    rft: Rft,
    /// σ of the exploration noise.
    std: f64,
}

/// RFT's nets in a checkpoint: TD3's and the reference policy.
#[derive(Module, Debug)]
pub struct RftNets {
    pub td3: Td3Nets,
    pub reference: Actor,
}

impl RftMethod {
    pub(super) fn new(cfg: &TrainConfig, nets: &NetsConfig, device: &Device) -> Self {
        let agent = Td3Agent::new(cfg.td3.clone(), nets, device);
        Self { rft: Rft::new(agent, cfg.rft.clone()), std: cfg.exploration_std }
    }
}

impl Method for RftMethod {
    /// The reference policy stays on the host with the rollouts.
    fn moved(
        self: Box<Self>,
        nets: &NetsConfig,
        device: &Device,
    ) -> Result<Box<dyn Method>, String> {
        let Self { mut rft, std } = *self;
        rft.td3 = rft.td3.moved(nets, device)?;
        Ok(Box::new(Self { rft, std }))
    }

    /// BC of the actor on the demo buffer for `rft.pretrain_epochs`, each evaluated into
    /// `pretrain.csv`; the pretrained actor then acts in the warm-up episodes.
    fn pretrain(&mut self, p: &mut dyn Pretraining) -> Result<WarmupPolicy, TrainError> {
        let cfg = p.cfg().clone();
        let r = &mut self.rft;
        let (epochs, len) = (cfg.rft.pretrain_epochs, cfg.rft.pretrain_epoch_len);
        p.open_log()?;
        for epoch in 0..epochs {
            for k in 0..len {
                let step = (epoch * len + k) as u64;
                let b = p.demos().sample(
                    &mut stream_rng(cfg.seed, Stream::Pretrain, step),
                    r.td3.cfg.batch_size,
                );
                r.pretrain_step(&b);
                if k % 500 == 499 {
                    p.progress("rft", epoch * len + k + 1, epochs * len)?;
                }
            }
            let policy = EvalPolicy::Mean(r.td3.actor_eval().clone());
            p.evaluate("rft", &policy, epoch as u64, ((epoch + 1) * len) as u64)?;
        }
        if cfg.rft.reference == RftReference::Pretrained {
            r.set_reference_to_actor();
        }
        Ok(WarmupPolicy::Policy(EvalPolicy::Mean(r.td3.actor_eval().clone())))
    }

    fn logs_diagnostics(&self) -> bool {
        true
    }

    fn act(&mut self, obs: &[f32], rng: &mut StdRng) -> (Vec<f32>, NoiseUsed) {
        (td3_base::gaussian_action(&self.rft.td3, obs, self.std, rng), NoiseUsed::Gaussian)
    }

    fn update_every(&self) -> u64 {
        self.rft.td3.cfg.update_every
    }

    fn update(
        &mut self,
        replay: &EpisodeReplay,
        demos: &EpisodeReplay,
        rng: &mut StdRng,
        b: &mut Batches,
    ) -> AgentStats {
        let s = self.rft.rl_train(replay, demos, rng, &mut b.main, &mut b.bc);
        AgentStats {
            update: s.update,
            rft_ratio: Some(s.ratio),
            v_loss: None,
            diag: UpdateDiag::Rft { bc_mse: s.bc_mse },
        }
    }

    fn diag_values(&self, s: &AgentStats, _probe: &[f32]) -> Vec<(String, f64)> {
        match s.diag {
            UpdateDiag::Rft { bc_mse } => rft_update_stats(
                s.rft_ratio.unwrap_or(0.0),
                bc_mse,
                self.rft.cfg.bc_coef,
                s.update.actor_loss,
            ),
            _ => Vec::new(),
        }
    }

    fn eval_policy(&self) -> EvalPolicy {
        td3_base::mean_policy(&self.rft.td3)
    }

    fn save(&self, dir: &Path) -> Result<(), String> {
        let nets = RftNets { td3: self.rft.td3.nets(), reference: self.rft.reference.clone() };
        nets.save_file(dir.join(NETS_FILE)).map_err(|e| format!("{NETS_FILE}: {e}"))?;
        self.rft.td3.save_optimizers(dir)
    }

    fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String> {
        let record =
            ModuleRecord::load(dir.join(NETS_FILE)).map_err(|e| format!("{NETS_FILE}: {e}"))?;
        // The reference acts on demo batches beside the rollouts, on the host.
        let template = RftNets {
            td3: Td3Nets::template(nets, device),
            reference: nets.actor.init(&crate::device::host_device()),
        };
        let n = template.try_load_record(record).map_err(|e| format!("{NETS_FILE}: {e}"))?;
        let r = &mut self.rft;
        r.td3 = Td3Agent::restore(r.td3.cfg.clone(), n.td3, dir, device)?;
        r.reference = n.reference;
        Ok(())
    }
}
