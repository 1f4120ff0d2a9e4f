//! What a run reports as it goes.

use std::path::Path;

use crate::config::TrainConfig;
use crate::dgn::RefitStats;
use crate::env::EnvError;

use super::log::EpisodeRow;
use crate::error::TrainError;
use crate::policy::Policy;
use crate::rollout::EvalRow;

/// What a run reports as it goes (progress bars, printing). Every method does nothing by
/// default; [`Silent`] is the observer that reports nothing.
#[allow(unused_variables)]
pub trait Observer {
    /// The run starts (or resumes) at env step `from_step`.
    fn started(&mut self, cfg: &TrainConfig, from_step: u64) {}
    /// Progress of a pretraining phase (`"bc"`, `"rft"`, `"iql"`) in gradient steps.
    fn pretrain(&mut self, phase: &str, done: usize, total: usize) {}
    /// An evaluation during pretraining (its `step` counts gradient steps).
    fn pretrain_eval(&mut self, phase: &str, row: &EvalRow) {}
    /// `done` of `total` warm-up episodes have run.
    fn warmup(&mut self, done: usize, total: usize) {}
    /// A training episode finished (its `train.csv` row).
    fn episode(&mut self, row: &EpisodeRow) {}
    /// An evaluation finished (its `eval.csv` row).
    fn eval(&mut self, row: &EvalRow) {}
    /// Right after [`eval`](Self::eval): the policy that evaluation measured and its episodes'
    /// reset seeds in order, for observers that look at the episodes (`dgn train
    /// --video-every`). Replaying seed `seeds[i]` under `policy` on a fresh env repeats episode
    /// `i`, except for IBRL, whose evaluation samples its soft choice where [`Policy`] takes
    /// the greedy one.
    fn eval_policy(&mut self, step: u64, policy: &Policy, seeds: &[u64]) {}
    /// DGN refitted its covariance model at env step `step`.
    fn refit(&mut self, step: u64, stats: &RefitStats) {}
    /// A checkpoint was written to `dir`.
    fn checkpoint(&mut self, step: u64, dir: &Path) {}
    /// A failed reset or step of a warm-up or training episode (`during` names which); it is
    /// counted, and the run goes on unless it completes `max_consecutive_env_failures` in a row.
    /// Evaluations count theirs in [`EvalRow::env_errors`].
    fn env_error(&mut self, during: &str, error: &EnvError) {}
    /// Something the run chose for itself that its caller should know, such as burn's learner
    /// standing in for the fused one on a GPU.
    fn note(&mut self, msg: &str) {}
    /// Asked at each training episode's end and at each progress report of pretraining and
    /// warm-up: `true` stops the run there with [`TrainError::Stopped`] (checkpointed first in
    /// the RL loop), so a caller can stop cleanly instead of killing the process.
    fn should_stop(&mut self) -> bool {
        false
    }
}

/// [`TrainError::Stopped`] before the RL loop, where nothing is checkpointed.
pub(super) fn stop_if_asked(observer: &mut dyn Observer) -> Result<(), TrainError> {
    match observer.should_stop() {
        true => Err(TrainError::Stopped { step: 0, checkpointed: false }),
        false => Ok(()),
    }
}

/// Reports nothing.
pub struct Silent;
impl Observer for Silent {}
