//! Checkpoints of a run: `checkpoints/step-<S>/` holds the method's state (nets, targets,
//! optimisers; DGN's covariance net and counters), the replay and the run's counters, and a `manifest.json` of their
//! sizes and checksums; `checkpoints/LATEST` names the newest. Written in a temporary directory
//! and renamed into place, so a kill at any moment leaves the previous checkpoint intact. The
//! newest two are kept, so a checkpoint damaged after it was written (a disk error, a partial
//! copy back from a cluster's scratch space) costs one checkpoint interval, not the run.

use std::fs::{self, File};
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dgn::ShutOff;
use crate::manifest;
use crate::method::Method;
use crate::replay::{EpisodeReplay, ReplayConfig};

/// The checkpoint layout this build writes. Version 1 (before IBRL, RFT and IQL existed) had
/// no `format` field and a shorter `train.csv`; version 2 kept DGN's refit count and latest
/// refit in `state.json`, where version 3 gives each method its own state (DGN's `dgn.json`).
pub const FORMAT: u32 = 3;

/// The versions this build resumes: its own, and 2, whose DGN state it reads from `state.json`.
const READS: [u32; 2] = [2, 3];

const LATEST: &str = "LATEST";

/// Checkpoints kept: the one just written and the one before it.
const KEEP: usize = 2;

/// Counters and small state, saved with each checkpoint as `state.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Counters {
    /// [`FORMAT`] of the writer (absent, i.e. 1, in older runs).
    #[serde(default = "format_one")]
    pub format: u32,
    pub step: u64,
    pub episode: u64,
    pub updates: u64,
    /// The window of training successes, for `train.csv`'s `recent_success` (DGN keeps its
    /// own for the shut-off).
    pub shutoff: ShutOff,
    pub wall_s: f64,
    pub train_rows: u64,
    pub eval_rows: u64,
    /// Absent (all zero) in runs from before env errors were counted.
    #[serde(default)]
    pub env_failures: EnvFailures,
}

/// The env failures of a training run (warm-up and training episodes; evaluations count theirs
/// in `eval.csv`).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct EnvFailures {
    /// Episodes that a step error ended (`train.csv`'s `unstable_episodes`).
    pub unstable_episodes: u64,
    /// Resets that failed and were retried with another seed (`failed_resets`).
    pub failed_resets: u64,
    /// Failures since the last episode that ran without one; the run stops when it reaches
    /// `max_consecutive_env_failures`.
    pub streak: u64,
}

fn format_one() -> u32 {
    1
}

/// Writes checkpoint `step-<S>` under `root`, points `LATEST` at it and keeps the one before
/// it. Checkpoints past `S` are removed: a resume from an older one abandoned them.
pub fn save(
    root: &Path,
    method: &dyn Method,
    replay: &EpisodeReplay,
    c: &Counters,
) -> Result<PathBuf, String> {
    let name = step_name(c.step);
    let dir = root.join(&name);
    let tmp = root.join(format!(".{name}.tmp"));
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e: std::io::Error| format!("{}: {e}", p.display())
    };
    let _ = fs::remove_dir_all(&tmp);
    fs::create_dir_all(&tmp).map_err(io(&tmp))?;
    method.save(&tmp)?;
    let replay_file = tmp.join("replay.bin");
    let mut w = BufWriter::new(File::create(&replay_file).map_err(io(&replay_file))?);
    replay.write_to(&mut w).and_then(|_| w.flush()).map_err(io(&replay_file))?;
    let json = serde_json::to_string_pretty(c).map_err(|e| e.to_string())?;
    fs::write(tmp.join("state.json"), json).map_err(io(&tmp))?;
    manifest::write(&tmp)?;
    let _ = fs::remove_dir_all(&dir);
    fs::rename(&tmp, &dir).map_err(io(&dir))?;
    let latest_tmp = root.join(".LATEST.tmp");
    fs::write(&latest_tmp, &name).map_err(io(&latest_tmp))?;
    fs::rename(&latest_tmp, root.join(LATEST)).map_err(io(root))?;
    // Newest first: this one, then KEEP − 1 older ones.
    let mut kept = 0;
    for (step, path) in step_dirs(root).into_iter().rev() {
        let keep = step <= c.step && kept < KEEP;
        kept += keep as usize;
        if !keep {
            let _ = fs::remove_dir_all(path);
        }
    }
    // Temporary directories of writes that a kill interrupted.
    for e in fs::read_dir(root).into_iter().flatten().flatten() {
        let n = e.file_name().to_string_lossy().to_string();
        if n.starts_with(".step-") && n.ends_with(".tmp") {
            let _ = fs::remove_dir_all(e.path());
        }
    }
    Ok(dir)
}

/// The checkpoint a resume starts from, and what was passed over to reach it.
#[derive(Debug)]
pub struct Found {
    pub dir: PathBuf,
    /// One line per checkpoint skipped (damaged, or named by `LATEST` but absent), or for an
    /// old checkpoint that has no manifest to verify; for the run's log.
    pub notes: Vec<String>,
}

/// The newest intact checkpoint under `root`: every `step-<S>` directory is tried, newest
/// first, against its manifest. `None` if there is none at all; an error naming each one's
/// fault if all are damaged.
pub fn latest(root: &Path) -> Result<Option<Found>, String> {
    let file = root.join(LATEST);
    let named = match fs::read_to_string(&file) {
        Ok(name) => Some(name.trim().to_string()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(format!("{}: {e}", file.display())),
    };
    let dirs = step_dirs(root);
    let mut notes = Vec::new();
    if let Some(n) = &named {
        if !dirs.iter().any(|(_, p)| p.file_name().is_some_and(|f| f == n.as_str())) {
            notes.push(format!("{LATEST} names {n}, which is not there"));
        }
    }
    for (_, dir) in dirs.iter().rev() {
        let name = dir.file_name().unwrap_or_default().to_string_lossy().to_string();
        match manifest::verify(dir) {
            Ok(verified) => {
                if verified == manifest::Verified::Unchecked {
                    notes.push(format!(
                        "{name} has no {} (written before checksums), so it is not verified",
                        manifest::FILE
                    ));
                }
                if !notes.is_empty() {
                    notes.push(format!("resuming from {name}"));
                }
                return Ok(Some(Found { dir: dir.clone(), notes }));
            }
            Err(e) => notes.push(format!("checkpoint {name} is damaged: {e}")),
        }
    }
    match (dirs.is_empty(), named) {
        (true, None) => Ok(None),
        _ => Err(format!("no intact checkpoint to resume from: {}", notes.join("; "))),
    }
}

fn step_name(step: u64) -> String {
    format!("step-{step:09}")
}

/// `step-<S>` directories under `root`, oldest first.
fn step_dirs(root: &Path) -> Vec<(u64, PathBuf)> {
    let mut dirs: Vec<(u64, PathBuf)> = fs::read_dir(root)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            let step = n.strip_prefix("step-")?.parse().ok()?;
            e.path().is_dir().then(|| (step, e.path()))
        })
        .collect();
    dirs.sort();
    dirs
}

/// Reads the counters of checkpoint `dir`, refusing another format version by number.
pub fn read_counters(dir: &Path) -> Result<Counters, String> {
    let json =
        fs::read_to_string(dir.join("state.json")).map_err(|e| format!("state.json: {e}"))?;
    let v: serde_json::Value =
        serde_json::from_str(&json).map_err(|e| format!("state.json: {e}"))?;
    let format = v.get("format").and_then(|f| f.as_u64()).unwrap_or(1);
    if !READS.iter().any(|&r| r as u64 == format) {
        return Err(format!(
            "state.json: checkpoint format version {format}; this dgn-rs reads versions {} \
             only. Start the run afresh (a new --out directory), or resume it with the dgn-rs \
             that wrote it",
            READS.map(|r| r.to_string()).join(" and ")
        ));
    }
    serde_json::from_value(v).map_err(|e| format!("state.json: {e}"))
}

/// Restores the method and the replay from checkpoint `dir`.
pub fn restore(
    dir: &Path,
    method: &mut dyn Method,
    nets: &crate::nets::NetsConfig,
    replay_cfg: ReplayConfig,
    device: &burn::tensor::Device,
) -> Result<EpisodeReplay, String> {
    method.load(dir, nets, device)?;
    let f = File::open(dir.join("replay.bin")).map_err(|e| format!("replay.bin: {e}"))?;
    EpisodeReplay::read_from(replay_cfg, &mut BufReader::new(f))
        .map_err(|e| format!("replay.bin: {e}"))
}
