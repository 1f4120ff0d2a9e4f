//! The error a run returns.

use std::path::{Path, PathBuf};

use crate::device::DeviceError;
use crate::env::EnvError;

/// Errors of a run, each naming what failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The config failed [`TrainConfig::validate`] (the message names the keys).
    #[error("invalid config: {0}")]
    Config(String),
    /// The learner's device cannot be used (the message names the missing feature or library).
    #[error(transparent)]
    Device(#[from] DeviceError),
    /// The [`EnvFactory`] could not make an environment.
    #[error("environment: {0}")]
    Env(String),
    /// The demos do not fit the run (too few, other dims, or against [`crate::DemoCut`]).
    #[error("demos: {0}")]
    Demos(String),
    /// Reading or writing a file of the run directory failed.
    #[error("{path}: {msg}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        msg: String,
    },
    /// A checkpoint could not be written or restored.
    #[error("checkpoint {path}: {msg}")]
    Checkpoint {
        /// The checkpoint directory.
        path: PathBuf,
        /// What went wrong.
        msg: String,
    },
    /// `count` (= `max_consecutive_env_failures`) env failures in a row; `last` is the last.
    #[error(
        "the environment failed {count} times in a row, reaching max_consecutive_env_failures \
         = {count}; the last failure, in {during}: {last}. No checkpoint or DONE was written for \
         this point: resuming continues from the last checkpoint"
    )]
    EnvFailures {
        /// Failures in a row.
        count: u64,
        /// Where the last one happened.
        during: String,
        /// The last failure.
        last: EnvError,
    },
    /// [`Observer::should_stop`] asked the run to stop (a Ctrl-C, a time limit). In the RL loop
    /// the run stopped at an episode's end, after a checkpoint: `resume` continues it exactly.
    /// In pretraining or warm-up, which resume does not checkpoint, it starts over.
    #[error("stopped at env step {step}, as the caller asked{}", if *.checkpointed { "; the checkpoint there resumes the run" } else { " (before the RL loop: a resume starts the run over)" })]
    Stopped {
        /// The env step reached.
        step: u64,
        /// Whether a checkpoint was written at `step`.
        checkpointed: bool,
    },
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |e| TrainError::Io { path: path.to_path_buf(), msg: e.to_string() }
}
