//! `dgn train`: resolves a run's config (an embedded or given TOML file plus command-line
//! overrides), loads the demos, and runs `dgn_core::train` on the robosuite task.

use std::path::{Path, PathBuf};

use dgn_core::advanced::set_toml_key;
use dgn_core::report::{EvalRow, Summary};
use dgn_core::{Algo, Observer};
use envs::TaskKind;

pub use crate::progress::{clock, pretrain_progress, ProgressObserver};
pub use crate::run_dir::{keep_policy, kept_policy_dir, RunConfig};

use crate::rl_env::{load_demos, TaskEnv};

/// `[(stem, include_str!(configs/stem.toml)), …]` for every task × algo × {paper, cpu}.
macro_rules! shipped_configs {
    ($($task:ident),+; $($algo:ident),+) => {
        shipped_configs!(@tasks [$($task),+] [$($algo),+])
    };
    (@tasks [$($task:ident),+] $algos:tt) => {
        shipped_configs!(@flat [] $( [$task] $algos )+)
    };
    (@flat [$($acc:tt)*] [$task:ident] [$($algo:ident),+] $($rest:tt)*) => {
        shipped_configs!(@flat [$($acc)* $(
            (concat!(stringify!($task), "_", stringify!($algo)),
             include_str!(concat!("../configs/", stringify!($task), "_", stringify!($algo), ".toml"))),
            (concat!(stringify!($task), "_", stringify!($algo), "_cpu"),
             include_str!(concat!("../configs/", stringify!($task), "_", stringify!($algo), "_cpu.toml"))),
        )+] $($rest)*)
    };
    (@flat [$($acc:tt)*]) => { [$($acc)*] };
}

/// The shipped configs (`configs/<task>_<algo>[_cpu].toml`), by file stem.
pub const CONFIGS: &[(&str, &str)] = &shipped_configs!(
    lift, can, square, tool_hang;
    dgn, rlpd, ibrl, rft, iql, bc
);

/// The file stem of the shipped config for `task`, `algo` and `preset` (`paper` or `cpu`):
/// `configs/<stem>.toml`.
pub fn shipped_config_stem(task: TaskKind, algo: Algo, preset: &str) -> Result<String, String> {
    let preset = dgn_core::Preset::parse(preset)?;
    let suffix = if preset == dgn_core::Preset::Cpu { "_cpu" } else { "" };
    Ok(format!("{}_{}{suffix}", task.name(), algo.name()))
}

/// The shipped config for `task`, `algo` and `preset` (`paper` or `cpu`).
pub fn shipped_config(task: TaskKind, algo: Algo, preset: &str) -> Result<&'static str, String> {
    let stem = shipped_config_stem(task, algo, preset)?;
    CONFIGS.iter().find(|(s, _)| *s == stem).map(|(_, t)| *t).ok_or(format!("no config {stem}"))
}

/// Where a config comes from and what to change in it.
#[derive(Debug, Clone, Default)]
pub struct ConfigRequest {
    /// A TOML file; otherwise the shipped one for task/algo/preset.
    pub file: Option<PathBuf>,
    pub task: Option<TaskKind>,
    pub algo: Option<Algo>,
    pub preset: Option<String>,
    /// Typed settings (the command line's own flags), applied to the parsed config.
    pub flags: Flags,
    /// `(dotted key, value)` overrides (`--set`, a sweep's grid), applied last, in order.
    pub overrides: Vec<(String, String)>,
}

/// The settings `dgn train` has flags for, typed: each sets its field of the parsed config.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Flags {
    pub seed: Option<u64>,
    pub steps: Option<u64>,
    pub eval_every: Option<u64>,
    pub eval_episodes: Option<usize>,
    pub threads: Option<usize>,
    /// `demos.path`.
    pub demos: Option<PathBuf>,
    /// `demos.num`.
    pub num_demos: Option<usize>,
    /// `demos.filter`.
    pub filter: Option<String>,
}

impl Flags {
    fn apply(&self, cfg: &mut RunConfig) {
        let t = &mut cfg.train;
        t.seed = self.seed.unwrap_or(t.seed);
        t.steps = self.steps.unwrap_or(t.steps);
        t.eval_every = self.eval_every.unwrap_or(t.eval_every);
        t.eval_episodes = self.eval_episodes.unwrap_or(t.eval_episodes);
        t.threads = self.threads.unwrap_or(t.threads);
        if let Some(p) = &self.demos {
            t.demos.path = p.display().to_string();
        }
        t.demos.num = self.num_demos.unwrap_or(t.demos.num);
        if let Some(f) = &self.filter {
            t.demos.filter = f.clone();
        }
    }
}

/// The top-level keys a config file must give: those whose removal from a shipped config makes
/// it fail to parse (computed, so the list cannot go stale).
pub fn required_keys() -> Vec<String> {
    let text = shipped_config(TaskKind::Lift, Algo::Dgn, "cpu").expect("shipped config");
    let full: toml::Table = toml::from_str(text).expect("shipped configs parse");
    full.keys()
        .filter(|k| {
            let mut t = full.clone();
            t.remove(*k);
            RunConfig::from_table(t).is_err()
        })
        .map(|k| format!("`{k}`"))
        .collect()
}

/// The resolved config. Errors name the file and the key.
pub fn resolve_config(req: &ConfigRequest) -> Result<RunConfig, String> {
    let (origin, text) = match &req.file {
        Some(f) => (
            f.display().to_string(),
            std::fs::read_to_string(f).map_err(|e| format!("{}: {e}", f.display()))?,
        ),
        None => {
            let task = req.task.unwrap_or(TaskKind::Lift);
            let algo = req.algo.unwrap_or(Algo::Dgn);
            let preset = req.preset.as_deref().unwrap_or("cpu");
            let origin = format!("configs/{}.toml", shipped_config_stem(task, algo, preset)?);
            (origin, shipped_config(task, algo, preset)?.to_string())
        }
    };
    let doc: toml::Table = toml::from_str(&text).map_err(|e| format!("{origin}: {e}"))?;
    let mut cfg = RunConfig::from_table(doc).map_err(|e| {
        let mut msg = format!("{origin}: {e}");
        if e.starts_with("missing field") {
            msg += &format!(
                "; a config file needs the top-level keys {} (every other key has the official \
                 default); start from a shipped config such as configs/lift_dgn_cpu.toml",
                required_keys().join(", ")
            );
        }
        msg
    })?;
    // Explicit --task/--algo/--preset change a given file too.
    cfg.task = req.task.unwrap_or(cfg.task);
    cfg.train.algo = req.algo.unwrap_or(cfg.train.algo);
    if let Some(p) = &req.preset {
        cfg.train.preset = dgn_core::Preset::parse(p).map_err(|e| format!("--preset: {e}"))?;
    }
    req.flags.apply(&mut cfg);
    if !req.overrides.is_empty() {
        // The one path through strings: `--set` names any key of the file.
        let mut doc = cfg.to_table();
        for (k, v) in &req.overrides {
            set_toml_key(&mut doc, k, v).map_err(|e| format!("override {k}={v}: {e}"))?;
        }
        cfg = RunConfig::from_table(doc).map_err(|e| format!("{origin} (with overrides): {e}"))?;
    }
    cfg.validate().map_err(|e| format!("{origin}: {e}"))?;
    Ok(cfg)
}

/// The demos a config asks for (the default dataset when `demos.path` is empty).
pub fn demos_for(cfg: &RunConfig, progress: bool) -> Result<Vec<dgn_core::Trajectory>, String> {
    let task = cfg.task;
    if cfg.demos.num == 0 {
        return Ok(Vec::new());
    }
    let path = if cfg.demos.path.is_empty() {
        crate::demos::default_dataset(task, progress)?
    } else {
        PathBuf::from(&cfg.demos.path)
    };
    let filter = (!cfg.demos.filter.is_empty()).then_some(cfg.demos.filter.as_str());
    load_demos(&path, task, filter, demo_count(cfg))
}

/// How many demos a run loads: BC may clone a different number than the RL phase uses (IBRL on
/// ToolHang: 200 for BC, 50 for RL), so the first max(…) are loaded and each phase takes its
/// own prefix.
pub fn demo_count(cfg: &RunConfig) -> usize {
    if cfg.trains_bc() {
        cfg.demos.num.max(cfg.bc.num_demos)
    } else {
        cfg.demos.num
    }
}

/// Runs `cfg` into `out` (or continues it with `resume`); the run directory's `config.toml` is
/// `cfg.to_toml()`. Callers tune the allocator ([`dgn_core::tune_allocator`]) first.
pub fn run(
    cfg: &RunConfig,
    out: &Path,
    resume: bool,
    observer: &mut dyn Observer,
) -> Result<Summary, String> {
    run_timed(cfg, out, resume, observer).map(|(s, _)| s)
}

/// [`run`], with where the RL loop's time went (`dgn bench train`).
pub fn run_timed(
    cfg: &RunConfig,
    out: &Path,
    resume: bool,
    observer: &mut dyn Observer,
) -> Result<(Summary, dgn_core::Timings), String> {
    let task = cfg.task;
    // Before the demos load: a device that cannot run fails at once, naming what is missing.
    cfg.device.device().map_err(|e| e.to_string())?;
    dgn_core::set_threads(cfg.threads);
    let demos = demos_for(cfg, true)?;
    let horizon = cfg.env_horizon();
    let factory = move || TaskEnv::new(task, horizon);
    let extra = cfg.task_line();
    dgn_core::advanced::train_with_extra_keys(
        &cfg.train, &extra, &factory, &demos, out, resume, observer,
    )
    .map(|t| (t.summary, t.timings))
    .map_err(|e| e.to_string())
}

/// `step,success_rate` pairs as a text chart, one line per evaluation.
pub fn success_curve(evals: &[EvalRow]) -> String {
    let mut s = String::from("   step  success\n");
    for e in evals {
        let bar = "#".repeat((e.success_rate * 40.0).round() as usize);
        s += &format!("{:>7}  {:>5.1}%  {bar}\n", e.step, 100.0 * e.success_rate);
    }
    s
}
