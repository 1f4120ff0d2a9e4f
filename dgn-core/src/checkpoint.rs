//! Checkpoints of a run: `checkpoints/step-<S>/` holds the agent's nets, targets and optimiser
//! states, DGN's covariance net, the replay and the counters; `checkpoints/LATEST` names the
//! newest. Written in a temporary directory and renamed into place, so a kill at any moment
//! leaves the previous checkpoint intact.

use std::fs::{self, File};
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::store::ModuleRecord;
use serde::{Deserialize, Serialize};

use crate::agent::Agent;
use crate::dgn::{RefitStats, ShutOff};
use crate::exploration::Exploration;
use crate::replay::{EpisodeReplay, ReplayConfig};

/// The checkpoint layout this build writes and reads. Version 1 (before IBRL, RFT and IQL
/// existed) had no `format` field and a shorter `train.csv`.
pub const FORMAT: u32 = 2;

const LATEST: &str = "LATEST";

/// Counters and small state, saved with each checkpoint as `state.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Counters {
    /// [`FORMAT`] of the writer (absent, i.e. 1, in older runs).
    #[serde(default = "format_one")]
    pub format: u32,
    pub step: u64,
    pub episode: u64,
    pub updates: u64,
    pub refits: u64,
    /// The window of training successes (DGN's shut-off and the logged rate).
    pub shutoff: ShutOff,
    pub last_refit: Option<RefitStats>,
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

/// Writes checkpoint `step-<S>` under `root`, points `LATEST` at it and removes older ones.
pub fn save(
    root: &Path,
    agent: &Agent,
    exploration: &Exploration,
    replay: &EpisodeReplay,
    c: &Counters,
) -> Result<PathBuf, String> {
    let name = format!("step-{:09}", c.step);
    let dir = root.join(&name);
    let tmp = root.join(format!(".{name}.tmp"));
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e: std::io::Error| format!("{}: {e}", p.display())
    };
    let _ = fs::remove_dir_all(&tmp);
    fs::create_dir_all(&tmp).map_err(io(&tmp))?;
    agent.save(&tmp)?;
    if let Some(d) = exploration.dgn() {
        let rec = |f: &'static str| move |e: burn::store::RecordError| format!("{f}: {e}");
        d.net.clone().save_file(tmp.join("cov.bpk")).map_err(rec("cov.bpk"))?;
        d.opt.save(tmp.join("cov_optim.bpk")).map_err(rec("cov_optim.bpk"))?;
    }
    let replay_file = tmp.join("replay.bin");
    let mut w = BufWriter::new(File::create(&replay_file).map_err(io(&replay_file))?);
    replay.write_to(&mut w).and_then(|_| w.flush()).map_err(io(&replay_file))?;
    let json = serde_json::to_string_pretty(c).map_err(|e| e.to_string())?;
    fs::write(tmp.join("state.json"), json).map_err(io(&tmp))?;
    let _ = fs::remove_dir_all(&dir);
    fs::rename(&tmp, &dir).map_err(io(&dir))?;
    let latest_tmp = root.join(".LATEST.tmp");
    fs::write(&latest_tmp, &name).map_err(io(&latest_tmp))?;
    fs::rename(&latest_tmp, root.join(LATEST)).map_err(io(root))?;
    if let Ok(entries) = fs::read_dir(root) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().to_string();
            if n.starts_with("step-") && n != name {
                let _ = fs::remove_dir_all(e.path());
            }
        }
    }
    Ok(dir)
}

/// The newest checkpoint directory under `root`, if any.
pub fn latest(root: &Path) -> Result<Option<PathBuf>, String> {
    let file = root.join(LATEST);
    if !file.exists() {
        return Ok(None);
    }
    let name = fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    Ok(Some(root.join(name.trim())))
}

/// Reads the counters of checkpoint `dir`, refusing another format version by number.
pub fn read_counters(dir: &Path) -> Result<Counters, String> {
    let json =
        fs::read_to_string(dir.join("state.json")).map_err(|e| format!("state.json: {e}"))?;
    let v: serde_json::Value =
        serde_json::from_str(&json).map_err(|e| format!("state.json: {e}"))?;
    let format = v.get("format").and_then(|f| f.as_u64()).unwrap_or(1);
    if format != FORMAT as u64 {
        return Err(format!(
            "state.json: checkpoint format version {format}; this dgn-rs reads version {FORMAT} \
             only. Start the run afresh (a new --out directory), or resume it with the dgn-rs \
             that wrote it"
        ));
    }
    serde_json::from_value(v).map_err(|e| format!("state.json: {e}"))
}

/// Restores `agent`, `exploration` and the replay from checkpoint `dir`.
pub fn restore(
    dir: &Path,
    agent: &mut Agent,
    exploration: &mut Exploration,
    nets: &crate::nets::NetsConfig,
    replay_cfg: ReplayConfig,
    device: &burn::tensor::Device,
) -> Result<EpisodeReplay, String> {
    agent.load(dir, nets, device)?;
    if let Some(d) = exploration.dgn_mut() {
        let record =
            ModuleRecord::load(dir.join("cov.bpk")).map_err(|e| format!("cov.bpk: {e}"))?;
        let net = d.net.clone().try_load_record(record).map_err(|e| format!("cov.bpk: {e}"))?;
        d.net = net;
        crate::td3::reload_optimizer(&mut d.opt, dir, "cov_optim.bpk")?;
        d.refresh_eval();
    }
    let f = File::open(dir.join("replay.bin")).map_err(|e| format!("replay.bin: {e}"))?;
    EpisodeReplay::read_from(replay_cfg, &mut BufReader::new(f))
        .map_err(|e| format!("replay.bin: {e}"))
}
