//! IQL as the DGN fork runs it (`train_iql.py`, `rl/iql_agent.py`): offline updates on the
//! demos, then one update per env step online, acting with a sample of its Gaussian policy.
//! The learner is `crate::iql`; this file is its offline phase and what it adds to the loop.

use std::path::Path;

use burn::tensor::Device;
use rand::rngs::StdRng;

use super::{Method, Pretraining};
use crate::config::TrainConfig;
use crate::diagnostics::iql_values;
use crate::error::TrainError;
use crate::exploration::NoiseUsed;
use crate::iql::IqlAgent;
use crate::nets::NetsConfig;
use crate::replay::EpisodeReplay;
use crate::rng::{stream_rng, Stream};
use crate::rollout::{EvalPolicy, WarmupPolicy};
use crate::td3::UpdateStats;
use crate::updates::{AgentStats, Batches, UpdateDiag};

pub(super) struct IqlMethod {
    agent: IqlAgent,
    /// The nets' width and device, to reload the agent from a pretraining point.
    hidden: usize,
    device: Device,
}

impl IqlMethod {
    pub(super) fn new(cfg: &TrainConfig, nets: &NetsConfig, device: &Device) -> Self {
        let (obs_dim, action_dim) = (nets.actor.obs_dim, nets.actor.action_dim);
        let hidden = nets.actor.hidden;
        let agent = IqlAgent::new(cfg.iql.clone(), obs_dim, action_dim, hidden, device);
        Self { agent, hidden, device: device.clone() }
    }

    /// The agent [`IqlAgent::save`] wrote in `dir`, on this method's device.
    fn reload(&mut self, dir: &Path) -> Result<(), String> {
        let (obs_dim, action_dim) = self.agent.policy().dims();
        let cfg = self.agent.cfg.clone();
        self.agent = IqlAgent::load(cfg, obs_dim, action_dim, self.hidden, dir, &self.device)?;
        Ok(())
    }
}

impl Method for IqlMethod {
    fn moved(
        self: Box<Self>,
        nets: &NetsConfig,
        device: &Device,
    ) -> Result<Box<dyn Method>, String> {
        let hidden = nets.actor.hidden;
        Ok(Box::new(Self {
            agent: self.agent.moved(hidden, device)?,
            hidden,
            device: device.clone(),
        }))
    }

    /// `iql.offline_updates` updates on the replay (the demos alone at this point), with
    /// `diag.csv` rows every 500 and an evaluation of the mean action every
    /// `iql.offline_eval_every` (`train_iql.py:540-545`) into `pretrain.csv`, each followed by
    /// a resume point (update `k` draws from its own stream, so a resumed run is exact).
    fn pretrain(&mut self, p: &mut dyn Pretraining) -> Result<WarmupPolicy, TrainError> {
        let cfg = p.cfg().clone();
        let start = p.resume_point("iql", &mut |dir| self.reload(dir))? as usize;
        let q = &mut self.agent;
        let (n, every) = (cfg.iql.offline_updates, cfg.iql.offline_eval_every);
        // The file exists when an offline evaluation is due, as RFT's always does.
        let evaluates = every > 0 && n >= every;
        if evaluates {
            p.open_log()?;
        }
        if start == 0 {
            let values = iql_values(q, p.probe(), None);
            p.diag("offline", 0, 0, &values)?;
        }
        for k in start..n {
            let mut rng = stream_rng(cfg.seed, Stream::Pretrain, k as u64);
            let b = p.replay().sample(&mut rng, q.cfg.batch_size);
            let s = q.update(&b, &mut rng);
            if k % 500 == 499 {
                p.progress("iql", k + 1, n)?;
                let values = iql_values(q, p.probe(), Some(&s));
                p.diag("offline", (k + 1) as u64, 0, &values)?;
            }
            if evaluates && (k + 1) % every == 0 {
                let policy = EvalPolicy::GaussianMean(q.policy());
                let (round, step) = (((k + 1) / every - 1) as u64, (k + 1) as u64);
                p.evaluate("iql", &policy, round, step)?;
                if k + 1 < n {
                    p.save_point("iql", (k + 1) as u64, &|dir| q.save(dir))?;
                }
            }
        }
        Ok(WarmupPolicy::Uniform)
    }

    fn logs_diagnostics(&self) -> bool {
        true
    }

    fn act(&mut self, obs: &[f32], rng: &mut StdRng) -> (Vec<f32>, NoiseUsed) {
        (self.agent.act(obs, Some(rng)), NoiseUsed::Policy)
    }

    fn update_every(&self) -> u64 {
        self.agent.cfg.update_every
    }

    fn update(
        &mut self,
        replay: &EpisodeReplay,
        _demos: &EpisodeReplay,
        rng: &mut StdRng,
        b: &mut Batches,
    ) -> AgentStats {
        let q = &mut self.agent;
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

    fn diag_values(&self, s: &AgentStats, probe: &[f32]) -> Vec<(String, f64)> {
        match s.diag {
            UpdateDiag::Iql(st) => iql_values(&self.agent, probe, Some(&st)),
            _ => Vec::new(),
        }
    }

    fn eval_policy(&self) -> EvalPolicy {
        EvalPolicy::GaussianMean(self.agent.policy())
    }

    fn save(&self, dir: &Path) -> Result<(), String> {
        self.agent.save(dir)
    }

    fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String> {
        let (obs_dim, action_dim) = self.agent.policy().dims();
        let (cfg, hidden) = (self.agent.cfg.clone(), nets.actor.hidden);
        self.agent = IqlAgent::load(cfg, obs_dim, action_dim, hidden, dir, device)?;
        Ok(())
    }
}
