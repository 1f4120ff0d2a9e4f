//! `dgn demos`: robomimic-format datasets from the scripted experts, and the default datasets
//! training uses when none is given.

use std::path::{Path, PathBuf};

use envs::experts::{self, Operator, Style};
use envs::record::{record_episode, RecordConfig};
use envs::robomimic::{write_set, Demo, DemoSet};
use envs::{EnvConfig, PhysicsOrder, RobosuiteEnv, TaskKind};

dgn_core::named_enum! {
    "style";
    /// Which kind of dataset: robomimic's proficient-human (`ph`) or multi-human (`mh`) flavour.
    pub enum DatasetStyle {
        Ph = "ph",
        /// Three operators (better, okay, worse), interleaved, with `mask/<operator>` lists.
        Mh = "mh",
    }
}

/// What to generate: `n` successful demos of `task` in `style`, from `seed`, simulated in the
/// `physics` order (recorded in `data@env_args`, so `dgn replay` replays them in the same order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DemoSpec {
    pub task: TaskKind,
    pub n: usize,
    pub style: DatasetStyle,
    pub seed: u64,
    pub physics: PhysicsOrder,
}

impl DemoSpec {
    /// `n` demos of `task` in `style` from `seed`, in the default (fast) physics order.
    pub fn new(task: TaskKind, n: usize, style: DatasetStyle, seed: u64) -> DemoSpec {
        DemoSpec { task, n, style, seed, physics: PhysicsOrder::Fast }
    }
}

/// What a generation run did.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GenerationStats {
    pub task: String,
    pub demos: usize,
    pub attempts: usize,
    pub success_rate: f64,
    pub mean_length: f64,
    pub samples: usize,
}

/// Env steps kept after the first success: robomimic's human demos end shortly after it.
const STEPS_AFTER_SUCCESS: usize = 5;

fn operator_name(op: Operator) -> &'static str {
    match op {
        Operator::Better => "better",
        Operator::Okay => "okay",
        Operator::Worse => "worse",
    }
}

/// Generates `n` successful expert demos for `task` and writes them to `out`. Deterministic:
/// attempt `k` starts episode `seed · 1_000_003 + k` as robosuite's `DataCollectionWrapper` does
/// ([`envs::record::start_recorded_episode`]: every demo replays exactly from its first state
/// and `model_file`), the expert's randomness is [`experts::episode_rng`] of the same seed (as in
/// [`experts::rollout`]), and failed attempts are skipped.
pub fn generate(spec: &DemoSpec, out: &Path, progress: bool) -> Result<GenerationStats, String> {
    let DemoSpec { task, n, style, seed, physics } = *spec;
    if n == 0 {
        return Err("--n must be at least 1".into());
    }
    let cfg = EnvConfig { physics, ..EnvConfig::new(task) };
    let mut env = RobosuiteEnv::new(cfg.clone()).map_err(|e| e.to_string())?;
    let rc = RecordConfig { steps_after_success: STEPS_AFTER_SUCCESS, max_steps: cfg.horizon };
    let bar = progress.then(|| {
        let b = indicatif::ProgressBar::new(n as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} [{bar:30}] {pos}/{len} demos, {elapsed} (eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b.set_message(format!("{task} {}", style.name()));
        b
    });
    let mut demos: Vec<Demo> = Vec::new();
    let mut masks: Vec<(String, Vec<String>)> = Vec::new();
    if style == DatasetStyle::Mh {
        masks = Operator::ALL.iter().map(|&o| (operator_name(o).to_string(), Vec::new())).collect();
    }
    // Enough for experts at the lowest target rate (25 %); give up early on one that
    // never succeeds.
    let max_attempts = 5 * n + 20;
    let mut attempts = 0;
    while demos.len() < n {
        if attempts >= max_attempts || (attempts >= 20 && demos.is_empty()) {
            return Err(format!(
                "{task}: only {} of {n} demos succeeded in {attempts} attempts",
                demos.len()
            ));
        }
        let k = demos.len();
        let (expert_style, op) = match style {
            DatasetStyle::Ph => (Style::Ph, None),
            DatasetStyle::Mh => {
                let op = Operator::ALL[k % 3];
                (Style::Mh(op), Some(op))
            }
        };
        let episode_seed = seed.wrapping_mul(1_000_003).wrapping_add(attempts as u64);
        attempts += 1;
        let mut expert = experts::expert(task, expert_style);
        let mut rng = experts::episode_rng(episode_seed);
        let mut started = false;
        let name = format!("demo_{k}");
        let demo = record_episode(&mut env, episode_seed, &name, rc, &mut |env: &RobosuiteEnv| {
            if !started {
                expert.reset(env, &mut rng);
                started = true;
            }
            expert.act(env)
        })
        .map_err(|e| e.to_string())?;
        if let Some(d) = demo {
            if let Some(op) = op {
                masks[Operator::ALL.iter().position(|&o| o == op).expect("operator")].1.push(name);
            }
            demos.push(d);
            if let Some(b) = &bar {
                b.inc(1);
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    // robomimic's conventional train/valid split (90/10), as its datasets carry.
    let n_valid = (n / 10).max(usize::from(n >= 2));
    let names: Vec<String> = demos.iter().map(|d| d.name.clone()).collect();
    masks.push(("train".into(), names[..n - n_valid].to_vec()));
    if n_valid > 0 {
        masks.push(("valid".into(), names[n - n_valid..].to_vec()));
    }
    let samples: usize = demos.iter().map(Demo::len).sum();
    let stats = GenerationStats {
        task: task.name().to_string(),
        demos: n,
        attempts,
        success_rate: n as f64 / attempts as f64,
        mean_length: samples as f64 / n as f64,
        samples,
    };
    let set = DemoSet { env_args: Some(cfg.robomimic_env_args()), demos, masks };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    write_set(out, &set, true).map_err(|e| e.to_string())?;
    Ok(stats)
}

/// Demos per task in the default datasets: the official DGN runs use the first 50 demos.
pub const DEFAULT_NUM_DEMOS: usize = 50;

/// Where default datasets are cached: `$DGN_CACHE_DIR`, else `$XDG_CACHE_HOME/dgn-rs`, else
/// `~/.cache/dgn-rs`.
pub fn cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("DGN_CACHE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("dgn-rs");
    }
    let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_else(std::env::temp_dir);
    home.join(".cache/dgn-rs")
}

/// The version of the default datasets' bytes, part of their cache file name: bump it whenever
/// generation changes what it writes. 2: episodes start as robosuite's `DataCollectionWrapper`
/// starts them, and `data@env_args` records the physics order.
pub const DEFAULT_DATASET_VERSION: u32 = 2;

/// The default ph dataset for `task`, generated deterministically (seed 0) on first use.
pub fn default_dataset(task: TaskKind, progress: bool) -> Result<PathBuf, String> {
    let name = format!("{}_ph_{DEFAULT_NUM_DEMOS}_seed0_v{DEFAULT_DATASET_VERSION}", task.name());
    let path = cache_dir().join(format!("demos/{name}.hdf5"));
    if !path.is_file() {
        if progress {
            eprintln!(
                "generating the default {task} dataset into {} (first use only)",
                path.display()
            );
        }
        let spec = DemoSpec::new(task, DEFAULT_NUM_DEMOS, DatasetStyle::Ph, 0);
        generate_atomic(&spec, &path, progress)?;
    }
    Ok(path)
}

/// [`generate`] into a temporary file renamed into place: processes that race to make the same
/// file (parallel runs on first use) each see either no file or a whole one.
pub fn generate_atomic(
    spec: &DemoSpec,
    out: &Path,
    progress: bool,
) -> Result<GenerationStats, String> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let tmp = out.with_extension(format!("hdf5.tmp{}", std::process::id()));
    let stats = generate(spec, &tmp, progress);
    let stats = stats.inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })?;
    std::fs::rename(&tmp, out).map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(stats)
}
