//! A method: everything one algorithm adds to the loop of [`crate::train`], behind one trait.
//! The loop asks its [`Method`] to pretrain, act, update, evaluate and checkpoint, and never
//! names one; [`build`] is the one place that does.
//!
//! | method | file | learner | action (eq. 1 / 3) | pretraining |
//! |---|---|---|---|---|
//! | RLPD | `rlpd.rs` | TD3 | `μ(s) + σ·N(0, I)` | none |
//! | DGN | `dgn.rs` | TD3 | `μ(s) + N(0, Σ_φ(s))`, refit every 1000 steps, §3.4 shut-off | none |
//! | IBRL | `ibrl.rs` | TD3, BC-aware bootstrap | soft choice of `μ(s) + σ·N(0, I)` and `π_BC(s)` | the BC policy |
//! | RFT | `rft.rs` | TD3 + ratio-weighted BC term | `μ(s) + σ·N(0, I)` | BC of the actor |
//! | IQL | `iql.rs` | IQL | a sample of its Gaussian policy | offline updates |
//!
//! Adding one: a file here implementing [`Method`], a variant of [`Algo`] (`config.rs`) and its
//! arm in [`build`] (`docs/ARCHITECTURE.md`, "Adding a method").

use std::path::Path;

use burn::tensor::Device;
use rand::rngs::StdRng;

use crate::config::{Algo, TrainConfig};
use crate::dgn::RefitStats;
use crate::error::TrainError;
use crate::exploration::NoiseUsed;
use crate::nets::{Actor, NetsConfig};
use crate::replay::EpisodeReplay;
use crate::rollout::{EvalPolicy, WarmupPolicy};
use crate::trajectory::Trajectory;
use crate::updates::{AgentStats, Batches};

mod dgn;
mod ibrl;
mod iql;
#[cfg(test)]
mod random;
mod rft;
mod rlpd;
mod td3_base;

/// What one algorithm adds to the shared loop. Every hook but acting, updating, evaluating and
/// checkpointing has a default that does nothing.
pub(crate) trait Method {
    /// This method with its learner on `device`, before any update (a fresh run: a checkpoint
    /// loads straight onto the device).
    fn moved(
        self: Box<Self>,
        nets: &NetsConfig,
        device: &Device,
    ) -> Result<Box<dyn Method>, String>;

    /// Step 2 of the loop: pretraining, and the policy the warm-up episodes then act with.
    fn pretrain(&mut self, _p: &mut dyn Pretraining) -> Result<WarmupPolicy, TrainError> {
        Ok(WarmupPolicy::Uniform)
    }

    /// Whether the run writes `pretrain.csv` and `diag.csv` (RFT, IQL).
    fn logs_diagnostics(&self) -> bool {
        false
    }

    /// Called before every env step's action: DGN's eq. 2 refit when one is due at `step`.
    fn refit_if_due(&mut self, _step: u64) -> Option<RefitStats> {
        None
    }

    /// The latest refit, for `train.csv`.
    fn last_refit(&self) -> Option<RefitStats> {
        None
    }

    /// Eq. 1 / 3: the exploration action at `obs`, and where it came from.
    fn act(&mut self, obs: &[f32], rng: &mut StdRng) -> (Vec<f32>, NoiseUsed);

    /// A training episode ended (DGN's shut-off window).
    fn episode_end(&mut self, _success: bool) {}

    /// Whether `train.csv` logs the share of actions the BC policy chose (IBRL).
    fn logs_bc_share(&self) -> bool {
        false
    }

    /// Env steps between update calls.
    fn update_every(&self) -> u64;

    /// One update call.
    fn update(
        &mut self,
        replay: &EpisodeReplay,
        demos: &EpisodeReplay,
        rng: &mut StdRng,
        b: &mut Batches,
    ) -> AgentStats;

    /// `diag.csv`'s values for update `s`, on the demo states `probe`.
    fn diag_values(&self, _s: &AgentStats, _probe: &[f32]) -> Vec<(String, f64)> {
        Vec::new()
    }

    /// The policy evaluations measure, on the host.
    fn eval_policy(&self) -> EvalPolicy;

    /// A second evaluation beside `policy`'s, logged in `eval_greedy.csv` (IBRL's
    /// `ibrl.greedy_eval`).
    fn greedy_eval_policy(&self, _policy: &EvalPolicy) -> Option<EvalPolicy> {
        None
    }

    /// Whether [`greedy_eval_policy`](Self::greedy_eval_policy) gives one.
    fn evaluates_greedily(&self) -> bool {
        false
    }

    /// Writes the method's state (nets, optimisers, its own counters) into checkpoint `dir`.
    fn save(&self, dir: &Path) -> Result<(), String>;

    /// Replaces the method's state by what [`save`](Self::save) wrote in `dir`.
    fn load(&mut self, dir: &Path, nets: &NetsConfig, device: &Device) -> Result<(), String>;
}

/// What pretraining may use of the run: its data, its evaluations and its logs.
pub(crate) trait Pretraining {
    /// The run's config.
    fn cfg(&self) -> &TrainConfig;
    /// The frozen demo buffer.
    fn demos(&self) -> &EpisodeReplay;
    /// The replay, which holds the demos before warm-up.
    fn replay(&self) -> &EpisodeReplay;
    /// Creates `pretrain.csv`, which [`evaluate`](Self::evaluate) appends to.
    fn open_log(&mut self) -> Result<(), TrainError>;
    /// Evaluates `policy` (round `round`, logged at gradient step `step`) into `pretrain.csv`.
    fn evaluate(
        &mut self,
        phase: &str,
        policy: &EvalPolicy,
        round: u64,
        step: u64,
    ) -> Result<(), TrainError>;
    /// Reports progress; `Err` when the caller asked the run to stop.
    fn progress(&mut self, phase: &str, done: usize, total: usize) -> Result<(), TrainError>;
    /// The demo states `diag.csv` probes the actor on.
    fn probe(&self) -> &[f32];
    /// Rows of `diag.csv`.
    fn diag(
        &mut self,
        phase: &str,
        update: u64,
        step: u64,
        values: &[(String, f64)],
    ) -> Result<(), TrainError>;
    /// Where a resumed run's pretraining goes on: the updates of `phase` a killed attempt saved
    /// with [`save_point`](Self::save_point), after `load` restored the method from that
    /// point's directory; 0 (and no `load`) when there is none. Call it before
    /// [`open_log`](Self::open_log), which then keeps `pretrain.csv`'s rows up to the point.
    fn resume_point(
        &mut self,
        phase: &str,
        load: &mut dyn FnMut(&Path) -> Result<(), String>,
    ) -> Result<u64, TrainError>;
    /// Saves pretraining's progress after `done` updates of `phase` (`save` writes the method
    /// into the directory it is given), so that a run killed later resumes from here rather
    /// than from the start. Every draw of pretraining must come from per-update streams.
    fn save_point(
        &mut self,
        phase: &str,
        done: u64,
        save: &dyn Fn(&Path) -> Result<(), String>,
    ) -> Result<(), TrainError>;
}

/// Whether `algo` needs a BC policy before it is built (IBRL's, trained or loaded first).
pub(crate) fn needs_bc_policy(algo: Algo) -> bool {
    algo == Algo::Ibrl
}

/// What makes a run's method: [`build`], or a test's own.
pub(crate) type Build =
    fn(&TrainConfig, &NetsConfig, &[Trajectory], Option<Actor>, &Device) -> Box<dyn Method>;

/// The method of `cfg.algo`, fresh (burn's RNG, seeded by the caller, initialises its nets).
/// `demos` are the RL demos; `bc_policy` is given when [`needs_bc_policy`].
pub(crate) fn build(
    cfg: &TrainConfig,
    nets: &NetsConfig,
    demos: &[Trajectory],
    bc_policy: Option<Actor>,
    device: &Device,
) -> Box<dyn Method> {
    match cfg.algo {
        Algo::Rlpd => Box::new(rlpd::RlpdMethod::new(cfg, nets, device)),
        Algo::Dgn => Box::new(dgn::DgnMethod::new(cfg, nets, demos, device)),
        Algo::Ibrl => {
            Box::new(ibrl::IbrlMethod::new(cfg, nets, bc_policy.expect("IBRL's BC policy"), device))
        }
        Algo::Rft => Box::new(rft::RftMethod::new(cfg, nets, device)),
        Algo::Iql => Box::new(iql::IqlMethod::new(cfg, nets, device)),
        Algo::Bc => unreachable!("BC runs without the env-step loop"),
    }
}

/// The checkpoint record of every method's nets.
const NETS_FILE: &str = "nets.bpk";
