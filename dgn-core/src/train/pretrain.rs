//! What a method's pretraining (RFT's actor BC, IQL's offline updates) may use of the run, and
//! its resume points: a run killed during a long pretraining (IQL's 25k offline updates) goes on
//! from the last point instead of from the start.

use std::fs;
use std::path::{Path, PathBuf};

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
    /// The point a resumed run found (none when it starts afresh or resumes a checkpoint).
    pub(super) point: Option<Point>,
    /// `pretrain.csv` rows to keep when it opens: those up to the point.
    pub(super) kept_rows: u64,
}

/// A saved pretraining point: `dir/point.json` names the phase and its updates done, beside
/// the method's own files.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(super) struct Point {
    pub(super) phase: String,
    pub(super) done: u64,
}

/// A run directory's pretraining point.
pub(super) fn point_dir(out: &Path) -> PathBuf {
    out.join("pretrain_point")
}

impl Point {
    /// The point in `out`, if one is there and readable (a damaged one is no point: pretraining
    /// then starts over, which is slower but exact).
    pub(super) fn find(out: &Path) -> Option<Point> {
        let text = fs::read_to_string(point_dir(out).join("point.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// `diag.csv` rows logged up to this point (pretraining's rows have step 0).
    pub(super) fn keeps(&self, update: u64, step: u64) -> bool {
        step == 0 && update <= self.done
    }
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
        let kept = self.kept_rows;
        self.log = Some(CsvLog::open(&path, EVAL_CSV_HEADER, kept, "pretrain", self.tb)?);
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

    fn resume_point(
        &mut self,
        phase: &str,
        load: &mut dyn FnMut(&Path) -> Result<(), String>,
    ) -> Result<u64, TrainError> {
        let Some(point) = self.point.take().filter(|p| p.phase == phase) else { return Ok(0) };
        let dir = point_dir(self.out);
        load(&dir).map_err(|msg| TrainError::Checkpoint { path: dir.clone(), msg })?;
        // The evaluations up to the point: pretrain.csv's step is the update count.
        let path = self.out.join("pretrain.csv");
        let text = fs::read_to_string(&path).unwrap_or_default();
        let step = |l: &str| l.split(',').next().and_then(|s| s.parse::<u64>().ok());
        self.kept_rows =
            text.lines().skip(1).filter(|l| step(l).is_some_and(|s| s <= point.done)).count()
                as u64;
        self.observer.note(&format!(
            "resuming {phase} pretraining after {} updates from {}",
            point.done,
            dir.display()
        ));
        Ok(point.done)
    }

    fn save_point(
        &mut self,
        phase: &str,
        done: u64,
        save: &dyn Fn(&Path) -> Result<(), String>,
    ) -> Result<(), TrainError> {
        // Written beside, then swapped in: a kill mid-write leaves the previous point whole.
        let (dir, tmp) = (point_dir(self.out), self.out.join("pretrain_point.tmp"));
        let _ = fs::remove_dir_all(&tmp);
        fs::create_dir_all(&tmp).map_err(io_err(&tmp))?;
        save(&tmp).map_err(|msg| TrainError::Checkpoint { path: tmp.clone(), msg })?;
        let point = Point { phase: phase.to_string(), done };
        let json = serde_json::to_string(&point).expect("a point serialises");
        fs::write(tmp.join("point.json"), json).map_err(io_err(&tmp))?;
        let _ = fs::remove_dir_all(&dir);
        fs::rename(&tmp, &dir).map_err(io_err(&dir))
    }
}
