//! What the TD3-based methods (RLPD, DGN, IBRL, RFT) share: the update call, Gaussian
//! exploration and the checkpoint of TD3's nets and optimisers.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;
use rand::rngs::StdRng;

use super::NETS_FILE;
use crate::exploration::{isotropic, perturb};
use crate::nets::NetsConfig;
use crate::replay::EpisodeReplay;
use crate::rollout::EvalPolicy;
use crate::td3::{Td3Agent, Td3Nets};
use crate::updates::{AgentStats, Batches};

/// The action dimension of the agent's actor.
pub(super) fn action_dim(agent: &Td3Agent) -> usize {
    agent.actor_eval().dims().1
}

/// Eq. 1 with isotropic noise: `clamp(μ(s) + σ·N(0, I))`.
pub(super) fn gaussian_action(
    agent: &Td3Agent,
    obs: &[f32],
    std: f64,
    rng: &mut StdRng,
) -> Vec<f32> {
    perturb(&agent.act_mean(obs, 1), &isotropic(std, action_dim(agent), rng))
}

/// One TD3 update call; RLPD's 50/50 demo batches when `mix_rate < 1`.
pub(super) fn update(
    agent: &mut Td3Agent,
    replay: &EpisodeReplay,
    demos: &EpisodeReplay,
    rng: &mut StdRng,
    b: &mut Batches,
) -> AgentStats {
    let mix = (agent.cfg.mix_rate < 1.0).then_some(demos);
    AgentStats { update: agent.rl_train(replay, mix, rng, &mut b.main), ..Default::default() }
}

/// `μ(s)`, on the host.
pub(super) fn mean_policy(agent: &Td3Agent) -> EvalPolicy {
    EvalPolicy::Mean(agent.actor_eval().clone())
}

/// Writes TD3's nets as one record (`nets.bpk`) and its optimiser states beside it.
pub(super) fn save(agent: &Td3Agent, dir: &Path) -> Result<(), String> {
    let err = |e: burn::store::RecordError| format!("{NETS_FILE}: {e}");
    agent.nets().save_file(dir.join(NETS_FILE)).map_err(err)?;
    agent.save_optimizers(dir)
}

/// Restores what [`save`] wrote, keeping the agent's bootstrap (IBRL's BC policy is not saved:
/// it is loaded again from its BC run).
pub(super) fn load(
    agent: &mut Td3Agent,
    dir: &Path,
    nets: &NetsConfig,
    device: &Device,
) -> Result<(), String> {
    let record =
        ModuleRecord::load(dir.join(NETS_FILE)).map_err(|e| format!("{NETS_FILE}: {e}"))?;
    let n = Td3Nets::template(nets, device)
        .try_load_record(record)
        .map_err(|e| format!("{NETS_FILE}: {e}"))?;
    let bootstrap = agent.bootstrap.clone();
    *agent = Td3Agent::restore(agent.cfg.clone(), n, dir, device)?;
    agent.bootstrap = bootstrap;
    Ok(())
}
