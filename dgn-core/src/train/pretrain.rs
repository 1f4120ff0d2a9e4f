//! What a method's pretraining (RFT's actor BC, IQL's offline updates) may use of the run.

use std::path::Path;

use super::log::{eval_csv, CsvLog, Tb, EVAL_CSV_HEADER};
use super::observer::{stop_if_asked, Observer};
use super::run::eval_round;
use crate::config::TrainConfig;
use crate::diagnostics::DiagLog;
use crate::error::{io_err, TrainError};
use crate::method::Pretraining;
use crate::replay::EpisodeReplay;
use crate::rollout::{EnvFactory, EvalPolicy};

/// What a method's pretraining uses of the run ([`Pretraining`]): its data, evaluations into
/// `pretrain.csv`, `diag.csv` and the observer.
pub(super) struct PretrainRun<'r, F: EnvFactory> {
    pub(super) cfg: &'r TrainConfig,
    pub(super) factory: &'r F,
    pub(super) out: &'r Path,
    pub(super) eval_envs: &'r mut Vec<F::Env>,
    pub(super) demos: &'r EpisodeReplay,
    pub(super) replay: &'r EpisodeReplay,
    pub(super) tb: &'r mut Tb,
    /// `pretrain.csv`, once opened.
    pub(super) log: Option<CsvLog>,
    pub(super) diag: Option<&'r mut (DiagLog, Vec<f32>)>,
    pub(super) observer: &'r mut dyn Observer,
}

impl<F: EnvFactory> Pretraining for PretrainRun<'_, F> {
    fn cfg(&self) -> &TrainConfig {
        self.cfg
    }

    fn demos(&self) -> &EpisodeReplay {
        self.demos
    }

    fn replay(&self) -> &EpisodeReplay {
        self.replay
    }

    fn open_log(&mut self) -> Result<(), TrainError> {
        let path = self.out.join("pretrain.csv");
        self.log = Some(CsvLog::open(&path, EVAL_CSV_HEADER, 0, "pretrain", self.tb)?);
        Ok(())
    }

    fn evaluate(
        &mut self,
        phase: &str,
        policy: &EvalPolicy,
        round: u64,
        step: u64,
    ) -> Result<(), TrainError> {
        let row = eval_round(self.cfg, self.factory, self.eval_envs, policy, round, step)?;
        let log = self.log.as_mut().expect("pretrain.csv opened before evaluating");
        log.append(&eval_csv(&row), self.tb)?;
        self.observer.pretrain_eval(phase, &row);
        Ok(())
    }

    fn progress(&mut self, phase: &str, done: usize, total: usize) -> Result<(), TrainError> {
        self.observer.pretrain(phase, done, total);
        stop_if_asked(self.observer)
    }

    fn probe(&self) -> &[f32] {
        self.diag.as_ref().map_or(&[], |(_, probe)| probe.as_slice())
    }

    fn diag(
        &mut self,
        phase: &str,
        update: u64,
        step: u64,
        values: &[(String, f64)],
    ) -> Result<(), TrainError> {
        let Some((log, _)) = self.diag.as_mut() else { return Ok(()) };
        log.rows(phase, update, step, values).map_err(io_err(log.path()))
    }
}
