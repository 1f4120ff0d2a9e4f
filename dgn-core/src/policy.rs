//! The trained policy a run hands back: what [`crate::train`] returns and what
//! [`Policy::load`] reads from a run directory.
//!
//! A run keeps its newest policy in `<run>/policy/`, rewritten (into a temporary directory, then
//! renamed) at every checkpoint and at the end: `policy.json` (the dims and the run's config,
//! from which the nets are rebuilt), one burn record per net, and a `manifest.json` of their
//! checksums that [`Policy::load`] checks first.

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use crate::config::{Algo, TrainConfig};
use crate::error::TrainError;
use crate::ibrl::{IbrlChoice, IbrlConfig};
use crate::iql::IqlNetConfigs;
use crate::rng::{stream_rng, Stream};
use crate::rollout::EvalPolicy;

/// The layout of `policy/` this build writes and reads.
const FORMAT: u32 = 1;

/// A trained policy: the deterministic evaluation action of its method (TD3's `μ(s)` for RLPD,
/// DGN and RFT; IQL's tanh mean; BC's output; for IBRL the greedy choice between `μ(s)` and its
/// BC policy by the target critic). Cheap to clone; `act` runs on the CPU.
#[derive(Debug, Clone)]
pub struct Policy {
    eval: EvalPolicy,
    obs_dim: usize,
    action_dim: usize,
    device: Device,
}

/// `policy.json`.
#[derive(Serialize, Deserialize)]
struct Meta {
    format: u32,
    obs_dim: usize,
    action_dim: usize,
    /// The run's [`TrainConfig`] as TOML, to rebuild the nets from.
    config: String,
}

const ACTOR: &str = "actor.bpk";
const BC: &str = "bc.bpk";
const CRITIC_TARGET: &str = "critic_target.bpk";

impl Policy {
    /// The policy behind an evaluation snapshot; IBRL's soft choice becomes greedy, so that
    /// [`act`](Self::act) is deterministic.
    pub(crate) fn new(eval: EvalPolicy, obs_dim: usize, action_dim: usize) -> Policy {
        let eval = match eval {
            EvalPolicy::Ibrl { actor, choice, critic_target, subset } => EvalPolicy::Ibrl {
                actor,
                choice: IbrlChoice { greedy: true, ..choice },
                critic_target,
                subset,
            },
            other => other,
        };
        Policy { eval, obs_dim, action_dim, device: Device::flex() }
    }

    /// The state dimension `act` takes.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// The action dimension `act` returns; each component is in `[-1, 1]`.
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// The action for state `obs`; the same state always gives the same action.
    ///
    /// # Panics
    /// If `obs.len() != self.obs_dim()`; [`try_act`](Self::try_act) returns an error instead.
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        self.try_act(obs).unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`act`](Self::act), with an error for a state of the wrong dimension.
    pub fn try_act(&self, obs: &[f32]) -> Result<Vec<f32>, String> {
        if obs.len() != self.obs_dim {
            return Err(format!(
                "Policy::act: a state of {} values, expected obs_dim = {}",
                obs.len(),
                self.obs_dim
            ));
        }
        // Only a stochastic choice would draw from it; the greedy one does not.
        let mut rng = stream_rng(0, Stream::Eval, 0);
        Ok(self.eval.act(obs, &self.device, &mut rng))
    }

    /// The newest policy of run directory `run_dir`: that of its latest checkpoint, or of the
    /// finished run. `run_dir` may also be a policy directory itself (one holding
    /// `policy.json`, such as a copy of a run's `policy/` kept aside). Errors name the file.
    pub fn load(run_dir: impl AsRef<Path>) -> Result<Policy, TrainError> {
        let given = run_dir.as_ref();
        let dir = if given.join("policy.json").is_file() {
            given.to_path_buf()
        } else {
            given.join("policy")
        };
        let meta_file = dir.join("policy.json");
        let err = |path: &Path, msg: String| TrainError::Io { path: path.to_path_buf(), msg };
        let text = fs::read_to_string(&meta_file).map_err(|e| {
            err(&meta_file, format!("{e} (not a run directory, or no checkpoint written yet?)"))
        })?;
        // Policies written before manifests existed load unchecked.
        crate::manifest::verify(&dir).map_err(|e| err(&dir, e))?;
        let meta: Meta = serde_json::from_str(&text).map_err(|e| err(&meta_file, e.to_string()))?;
        if meta.format != FORMAT {
            let msg = format!("policy format {}; this dgn-core reads {FORMAT}", meta.format);
            return Err(err(&meta_file, msg));
        }
        let cfg = TrainConfig::from_toml(&meta.config).map_err(|e| err(&meta_file, e))?;
        let (obs_dim, action_dim) = (meta.obs_dim, meta.action_dim);
        let nets = cfg.nets(obs_dim, action_dim);
        let plain = Device::flex();
        let eval = match cfg.algo {
            Algo::Bc => {
                EvalPolicy::Mean(load_net(&dir, ACTOR, nets.bc.actor_config().init(&plain))?)
            }
            Algo::Iql => {
                let cfgs = IqlNetConfigs::new(&cfg.iql, obs_dim, action_dim, nets.actor.hidden);
                EvalPolicy::GaussianMean(load_net(&dir, ACTOR, cfgs.zeroed().actor.init(&plain))?)
            }
            Algo::Ibrl => {
                let bc = load_net(&dir, BC, nets.bc.actor_config().init(&plain))?;
                EvalPolicy::Ibrl {
                    actor: load_net(&dir, ACTOR, nets.actor.init(&plain))?,
                    choice: IbrlChoice::new(bc, &IbrlConfig { greedy: true, ..cfg.ibrl.clone() }),
                    critic_target: load_net(&dir, CRITIC_TARGET, nets.critic.init(&plain))?,
                    subset: cfg.td3.target_subset,
                }
            }
            Algo::Rlpd | Algo::Dgn | Algo::Rft => {
                EvalPolicy::Mean(load_net(&dir, ACTOR, nets.actor.init(&plain))?)
            }
        };
        Ok(Policy::new(eval, obs_dim, action_dim))
    }

    /// Writes this policy as `dir` (replacing it), for [`load`](Self::load).
    pub(crate) fn save(&self, dir: &Path, cfg: &TrainConfig) -> Result<(), String> {
        let name = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        let tmp = dir.with_file_name(format!(".{name}.tmp"));
        let io = |p: PathBuf| move |e: std::io::Error| format!("{}: {e}", p.display());
        let _ = fs::remove_dir_all(&tmp);
        fs::create_dir_all(&tmp).map_err(io(tmp.clone()))?;
        match &self.eval {
            EvalPolicy::Mean(a) => save_net(&tmp, ACTOR, a)?,
            EvalPolicy::GaussianMean(a) => save_net(&tmp, ACTOR, a)?,
            EvalPolicy::Ibrl { actor, choice, critic_target, .. } => {
                save_net(&tmp, ACTOR, actor)?;
                save_net(&tmp, BC, &choice.bc)?;
                save_net(&tmp, CRITIC_TARGET, critic_target)?;
            }
        }
        let meta = Meta {
            format: FORMAT,
            obs_dim: self.obs_dim,
            action_dim: self.action_dim,
            config: cfg.to_toml(),
        };
        let json = serde_json::to_string_pretty(&meta).map_err(|e| e.to_string())?;
        fs::write(tmp.join("policy.json"), json).map_err(io(tmp.join("policy.json")))?;
        crate::manifest::write(&tmp)?;
        let _ = fs::remove_dir_all(dir);
        fs::rename(&tmp, dir).map_err(io(dir.to_path_buf()))
    }
}

/// `template` with the record `dir/file` loaded into it.
fn load_net<M: Module>(dir: &Path, file: &str, template: M) -> Result<M, TrainError> {
    let path = dir.join(file);
    let err = |msg: String| TrainError::Io { path: path.clone(), msg };
    let record = ModuleRecord::load(&path).map_err(|e| err(e.to_string()))?;
    template.try_load_record(record).map_err(|e| err(format!("{e} (a record of other nets?)")))
}

fn save_net<M: Module>(dir: &Path, file: &str, net: &M) -> Result<(), String> {
    let path = dir.join(file);
    net.clone().save_file(&path).map(|_| ()).map_err(|e| format!("{}: {e}", path.display()))
}
