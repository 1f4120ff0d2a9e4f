//! The run's logs: `train.csv`, the evaluation CSVs and their TensorBoard copies, and the
//! upgrades of older CSV layouts on resume.

use std::fs::{self, File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::checkpoint::EnvFailures;
use crate::dgn::RefitStats;
use crate::exploration::NoiseUsed;
use crate::tensorboard::EventWriter;
use crate::updates::AgentStats;

use crate::error::{io_err, TrainError};
use crate::rollout::EvalRow;

/// One row of `train.csv`: a finished training episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// The episode's index in the run, from 0.
    pub episode: u64,
    /// Env steps after this episode.
    pub step: u64,
    /// Env steps of the episode.
    pub length: usize,
    /// The sum of its rewards.
    pub ret: f64,
    /// Whether any step reported [`Step::success`](crate::Step::success).
    pub success: bool,
    /// Which exploration chose its last action.
    pub noise: NoiseUsed,
    /// Success rate of the last 10 training episodes (the shut-off's window).
    pub recent_success: f64,
    /// Means over the update calls during the episode (`None` before the first).
    pub updates: Option<AgentStats>,
    /// The latest DGN refit.
    pub refit: Option<RefitStats>,
    /// IBRL: the share of the episode's actions that came from the BC policy.
    pub bc_share: Option<f64>,
    /// The run's env failures so far (this episode's included).
    pub env_failures: EnvFailures,
    /// Wall-clock seconds of the run so far (over all its starts).
    pub wall_s: f64,
}

/// `train.csv`'s header: one column per [`EpisodeRow`] field.
pub const TRAIN_CSV_HEADER: &str = "episode,step,length,return,success,noise,recent_success,\
critic_loss,actor_loss,q_mean,dgn_nll,sigma_diag_mean,delta_sq_mean,bc_share,rft_ratio,v_loss,\
unstable_episodes,failed_resets,wall_s";

/// `train.csv`'s header before the env-failure counts, which a resumed run upgrades (see
/// [`CsvLog::open`]).
pub(super) const TRAIN_CSV_HEADER_V2: &str =
    "episode,step,length,return,success,noise,recent_success,\
critic_loss,actor_loss,q_mean,dgn_nll,sigma_diag_mean,delta_sq_mean,bc_share,rft_ratio,v_loss,\
wall_s";

impl EpisodeRow {
    pub(super) fn csv(&self) -> String {
        let opt = |v: Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
        let (u, r) = (self.updates, self.refit);
        format!(
            "{},{},{},{},{},{},{:.2},{},{},{},{},{},{},{},{},{},{},{},{:.1}",
            self.episode,
            self.step,
            self.length,
            self.ret,
            self.success as u8,
            self.noise.name(),
            self.recent_success,
            opt(u.map(|u| u.update.critic_loss)),
            opt(u.map(|u| u.update.actor_loss)),
            opt(u.map(|u| u.update.q_mean)),
            opt(r.map(|r| r.nll_last_epoch)),
            opt(r.map(|r| r.sigma_diag_mean)),
            opt(r.map(|r| r.delta_sq_mean)),
            opt(self.bc_share),
            opt(u.and_then(|u| u.rft_ratio)),
            opt(u.and_then(|u| u.v_loss)),
            self.env_failures.unstable_episodes,
            self.env_failures.failed_resets,
            self.wall_s,
        )
    }
}

/// `eval.csv`'s header: one column per [`EvalRow`] field.
pub const EVAL_CSV_HEADER: &str = "step,success_rate,mean_return,episodes,mean_length,env_errors";

/// The evaluation CSVs' header before `env_errors`, which a resumed run upgrades.
pub(super) const EVAL_CSV_HEADER_V2: &str = "step,success_rate,mean_return,episodes,mean_length";

/// The `train.csv` columns a run also writes to TensorBoard, as `train/<column>` at the row's
/// `step`. Every CSV of a run goes into its events file this way, under these stable tags:
///
/// | tags | from | step |
/// |---|---|---|
/// | `train/return`, `train/success`, `train/length`, `train/recent_success`, `train/critic_loss`, `train/actor_loss`, `train/q_mean`, `train/dgn_nll`, `train/sigma_diag_mean`, `train/delta_sq_mean`, `train/bc_share`, `train/rft_ratio`, `train/v_loss`, `train/unstable_episodes`, `train/failed_resets` | `train.csv` | env steps at the episode's end |
/// | `eval/success_rate`, `eval/mean_return`, `eval/mean_length`, `eval/env_errors` ([`TB_EVAL_COLUMNS`]) | `eval.csv` | env steps |
/// | `eval_greedy/…`, the same four | IBRL's `eval_greedy.csv` | env steps |
/// | `pretrain/…`, the same four | RFT's `pretrain.csv` | gradient steps |
/// | `bc/…`, the same four | a BC run's `eval.csv` (IBRL's `bc/` too) | gradient steps |
///
/// A field the CSV leaves empty (a statistic the method lacks, or none yet: before the first
/// update or refit) writes no scalar. The values are the CSV's, as f32, so TensorBoard shows
/// what the CSVs hold, and a resumed run can write again, from its CSVs, the kept rows that its
/// `SessionLog.START` at the checkpoint's step hides (see [`crate::advanced::tensorboard`]).
pub const TB_TRAIN_COLUMNS: [&str; 15] = [
    "return",
    "success",
    "length",
    "recent_success",
    "critic_loss",
    "actor_loss",
    "q_mean",
    "dgn_nll",
    "sigma_diag_mean",
    "delta_sq_mean",
    "bc_share",
    "rft_ratio",
    "v_loss",
    "unstable_episodes",
    "failed_resets",
];

/// The evaluation CSVs' columns written to TensorBoard (see [`TB_TRAIN_COLUMNS`]).
pub const TB_EVAL_COLUMNS: [&str; 4] = ["success_rate", "mean_return", "mean_length", "env_errors"];

pub(super) fn eval_csv(r: &EvalRow) -> String {
    format!(
        "{},{:.4},{:.4},{},{:.1},{}",
        r.step, r.success_rate, r.mean_return, r.episodes, r.mean_length, r.env_errors
    )
}

/// Older CSV layouts that a resumed run rewrites to the current one: `(header, older header,
/// the older row in the current layout)`. Fields the older run did not log stay empty.
#[allow(clippy::type_complexity)]
pub(super) const CSV_UPGRADES: [(&str, &str, fn(&str) -> String); 2] = [
    (TRAIN_CSV_HEADER, TRAIN_CSV_HEADER_V2, train_row_from_v2),
    (EVAL_CSV_HEADER, EVAL_CSV_HEADER_V2, eval_row_from_v2),
];

/// Empty `unstable_episodes,failed_resets` before the last field (`wall_s`).
pub(super) fn train_row_from_v2(line: &str) -> String {
    match line.rsplit_once(',') {
        Some((head, wall)) => format!("{head},,,{wall}"),
        None => line.to_string(),
    }
}

pub(super) fn eval_row_from_v2(line: &str) -> String {
    format!("{line},")
}

/// An append-only CSV whose rows beyond a checkpoint are dropped on resume; each row also goes
/// to the run's events file.
pub(super) struct CsvLog {
    pub(super) path: PathBuf,
    pub(super) file: BufWriter<File>,
    pub(super) rows: Vec<EvalRow>,
    pub(super) tb: TbColumns,
}

impl CsvLog {
    /// Opens `path` keeping its first `keep_rows` rows; those at or past `tb`'s START step are
    /// written to `tb` again (under `prefix`), since the START hides their first copies.
    pub(super) fn open(
        path: &Path,
        header: &str,
        keep_rows: u64,
        prefix: &'static str,
        tb: &mut Tb,
    ) -> Result<CsvLog, TrainError> {
        let mut lines = vec![header.to_string()];
        if keep_rows > 0 {
            let f = File::open(path).map_err(io_err(path))?;
            let old: Vec<String> =
                BufReader::new(f).lines().collect::<Result<_, _>>().map_err(io_err(path))?;
            let found = old.first().map(String::as_str);
            let upgrade = CSV_UPGRADES
                .iter()
                .find(|(new, older, _)| *new == header && found == Some(*older))
                .map(|u| u.2);
            if (found != Some(header) && upgrade.is_none()) || old.len() < keep_rows as usize + 1 {
                return Err(TrainError::Io {
                    path: path.to_path_buf(),
                    msg: format!("expected header {header:?} and ≥ {keep_rows} rows to resume"),
                });
            }
            let kept = old[1..=keep_rows as usize].iter();
            lines.extend(kept.map(|l| upgrade.map_or_else(|| l.clone(), |u| u(l))));
        }
        let tmp = path.with_extension("csv.tmp");
        fs::write(&tmp, lines.join("\n") + "\n").map_err(io_err(&tmp))?;
        fs::rename(&tmp, path).map_err(io_err(path))?;
        let rows = if header == EVAL_CSV_HEADER {
            lines[1..].iter().filter_map(|l| parse_eval_row(l)).collect()
        } else {
            Vec::new()
        };
        let cols = TbColumns::new(prefix, header);
        tb.rows_since(&cols, lines[1..].iter().map(String::as_str))?;
        let file = OpenOptions::new().append(true).open(path).map_err(io_err(path))?;
        Ok(CsvLog { path: path.to_path_buf(), file: BufWriter::new(file), rows, tb: cols })
    }

    pub(super) fn append(&mut self, line: &str, tb: &mut Tb) -> Result<(), TrainError> {
        let f = &mut self.file;
        writeln!(f, "{line}").and_then(|_| f.flush()).map_err(io_err(&self.path))?;
        tb.row(&self.tb, line)?;
        tb.flush()
    }
}

/// Which columns of a CSV go to TensorBoard, and under which tags.
pub(super) struct TbColumns {
    pub(super) step: usize,
    /// `(column index, tag)`.
    pub(super) tags: Vec<(usize, String)>,
}

impl TbColumns {
    /// [`TB_TRAIN_COLUMNS`] of `train.csv`, or [`TB_EVAL_COLUMNS`] of an evaluation CSV.
    pub(super) fn new(prefix: &str, header: &str) -> TbColumns {
        let names: Vec<&str> = header.split(',').collect();
        let wanted: &[&str] =
            if header == TRAIN_CSV_HEADER { &TB_TRAIN_COLUMNS } else { &TB_EVAL_COLUMNS };
        let index = |c: &str| names.iter().position(|n| *n == c).expect("a column of the header");
        let tags = wanted.iter().map(|c| (index(c), format!("{prefix}/{c}"))).collect();
        TbColumns { step: index("step"), tags }
    }
}

/// A run's events file ([`crate::tensorboard`]), which begins with a `SessionLog.START`.
pub(super) struct Tb {
    pub(super) w: EventWriter,
    /// The START's step: TensorBoard hides the run's earlier events from this step on.
    pub(super) start: u64,
}

impl Tb {
    pub(super) fn create(dir: &Path, start: u64) -> Result<Tb, TrainError> {
        let mut w = EventWriter::create(dir).map_err(io_err(dir))?;
        w.session_start(start).map_err(io_err(w.path()))?;
        let mut tb = Tb { w, start };
        tb.flush()?;
        Ok(tb)
    }

    /// The numeric fields of a CSV row at its step; empty fields write nothing.
    pub(super) fn row(&mut self, cols: &TbColumns, line: &str) -> Result<(), TrainError> {
        let fields: Vec<&str> = line.split(',').collect();
        let Some(step) = fields.get(cols.step).and_then(|s| s.parse::<u64>().ok()) else {
            return Ok(());
        };
        for (k, tag) in &cols.tags {
            if let Some(v) = fields.get(*k).and_then(|f| f.parse::<f64>().ok()) {
                self.w.scalar(tag, step, v as f32).map_err(io_err(self.w.path()))?;
            }
        }
        Ok(())
    }

    /// Writes the rows (kept from before the START) at or past the START's step again.
    pub(super) fn rows_since<'l>(
        &mut self,
        cols: &TbColumns,
        lines: impl Iterator<Item = &'l str>,
    ) -> Result<(), TrainError> {
        for line in lines {
            let step = line.split(',').nth(cols.step).and_then(|s| s.parse::<u64>().ok());
            if step.is_some_and(|s| s >= self.start) {
                self.row(cols, line)?;
            }
        }
        self.flush()
    }

    pub(super) fn flush(&mut self) -> Result<(), TrainError> {
        self.w.flush().map_err(io_err(self.w.path()))
    }
}

/// Parses an `eval.csv` row.
pub(super) fn parse_eval_row(line: &str) -> Option<EvalRow> {
    let f: Vec<&str> = line.split(',').collect();
    Some(EvalRow {
        step: f.first()?.parse().ok()?,
        success_rate: f.get(1)?.parse().ok()?,
        mean_return: f.get(2)?.parse().ok()?,
        episodes: f.get(3)?.parse().ok()?,
        mean_length: f.get(4)?.parse().ok()?,
        // Empty in rows upgraded from before the column.
        env_errors: f.get(5).and_then(|e| e.parse().ok()).unwrap_or(0),
    })
}
