//! DGN (§3): RLPD's TD3 whose exploration noise is `N(0, Σ_φ(s))`, with `Σ_φ` fitted to the
//! demos' action deltas (eq. 2) every `dgn.update_every` env steps and shut off while the last
//! 10 training episodes succeed ≥ 50 % (§3.4). The model and its maths are `crate::dgn`; this
//! file is what DGN adds to the loop, and its own checkpoint state.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

use super::{td3_base, Method};
use crate::config::TrainConfig;
use crate::dgn::{DataGuidedNoise, RefitStats, ShutOff};
use crate::exploration::{isotropic, perturb, NoiseUsed};
use crate::nets::NetsConfig;
use crate::replay::EpisodeReplay;
use crate::rng::{stream_rng, stream_seed, with_burn_rng, Stream};
use crate::rollout::EvalPolicy;
use crate::td3::Td3Agent;
use crate::trajectory::Trajectory;
use crate::updates::{AgentStats, Batches};

/// DGN's counters in a checkpoint, beside its covariance net (`cov.bpk`, `cov_optim.bpk`).
const STATE_FILE: &str = "dgn.json";

pub(super) struct DgnMethod {
    agent: Td3Agent,
    model: Box<DataGuidedNoise>,
    /// What DGN keeps between steps, and checkpoints.
    state: DgnState,
    /// The run's seed, for the refits' streams.
    seed: u64,
}

/// The shut-off window, the refits so far (each refit's stream is its index) and the latest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct DgnState {
    shutoff: ShutOff,
    refits: u64,
    last_refit: Option<RefitStats>,
}

impl DgnMethod {
    pub(super) fn new(
        cfg: &TrainConfig,
        nets: &NetsConfig,
        demos: &[Trajectory],
        device: &Device,
    ) -> Self {
        let agent = Td3Agent::new(cfg.td3.clone(), nets, device);
        let model =
            DataGuidedNoise::new(cfg.dgn.clone(), &nets.cov, &nets.global_cov, demos, device);
        let state = DgnState { shutoff: ShutOff::new(&cfg.dgn), refits: 0, last_refit: None };
        Self { agent, model: Box::new(model), state, seed: cfg.seed }
    }
}

impl Method for DgnMethod {
    fn moved(
        self: Box<Self>,
        nets: &NetsConfig,
        device: &Device,
    ) -> Result<Box<dyn Method>, String> {
        let Self { agent, model, state, seed } = *self;
        Ok(Box::new(Self { agent: agent.moved(nets, device)?, model, state, seed }))
    }

    /// Eq. 2 against the current actor, every `update_every` env steps from step 0.
    fn refit_if_due(&mut self, step: u64) -> Option<RefitStats> {
        if !step.is_multiple_of(self.model.cfg.update_every) {
            return None;
        }
        let k = self.state.refits;
        let mut rng = stream_rng(self.seed, Stream::Refit, k);
        // Dropout masks come from burn's device RNG, seeded per refit.
        let dropout_seed = stream_seed(self.seed, Stream::Refit, k) ^ 0x5EED;
        let actor = self.agent.actor_eval();
        let device = self.model.device().clone();
        let stats = with_burn_rng(&device, dropout_seed, || self.model.refit(actor, &mut rng));
        self.state.refits += 1;
        self.state.last_refit = Some(stats);
        Some(stats)
    }

    fn last_refit(&self) -> Option<RefitStats> {
        self.state.last_refit
    }

    /// Eq. 3: `μ(s) + N(0, Σ_φ(s))`, or isotropic noise while shut off.
    fn act(&mut self, obs: &[f32], rng: &mut StdRng) -> (Vec<f32>, NoiseUsed) {
        let mu = self.agent.act_mean(obs, 1);
        if self.state.shutoff.is_off() {
            let d = td3_base::action_dim(&self.agent);
            let eps = isotropic(self.model.cfg.post_shutoff_std, d, rng);
            return (perturb(&mu, &eps), NoiseUsed::DgnShutOff);
        }
        (perturb(&mu, &self.model.sample(obs, rng)), NoiseUsed::Dgn)
    }

    fn episode_end(&mut self, success: bool) {
        self.state.shutoff.record(success);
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
        td3_base::save(&self.agent, dir)?;
        let rec = |f: &'static str| move |e: burn::store::RecordError| format!("{f}: {e}");
        self.model.net.clone().save_file(dir.join("cov.bpk")).map_err(rec("cov.bpk"))?;
        self.model.opt.save(dir.join("cov_optim.bpk")).map_err(rec("cov_optim.bpk"))?;
        let json = serde_json::to_string_pretty(&self.state).map_err(|e| e.to_string())?;
        std::fs::write(dir.join(STATE_FILE), json).map_err(|e| format!("{STATE_FILE}: {e}"))
    }

    fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String> {
        td3_base::load(&mut self.agent, dir, nets, device)?;
        let record =
            ModuleRecord::load(dir.join("cov.bpk")).map_err(|e| format!("cov.bpk: {e}"))?;
        let net =
            self.model.net.clone().try_load_record(record).map_err(|e| format!("cov.bpk: {e}"))?;
        self.model.net = net;
        crate::td3::reload_optimizer(&mut self.model.opt, dir, "cov_optim.bpk")?;
        self.model.refresh_eval();
        self.state = read_state(dir)?;
        Ok(())
    }
}

/// DGN's state from `dgn.json`, or from `state.json` in a format-2 checkpoint, which kept it
/// among the run's counters (before issue 25 gave each method its own state).
fn read_state(dir: &Path) -> Result<DgnState, String> {
    let file = if dir.join(STATE_FILE).is_file() { STATE_FILE } else { "state.json" };
    let text = std::fs::read_to_string(dir.join(file)).map_err(|e| format!("{file}: {e}"))?;
    serde_json::from_str(&text).map_err(|e| format!("{file}: DGN's state: {e}"))
}
