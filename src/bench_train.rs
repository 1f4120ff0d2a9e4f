//! `dgn bench train`: one short training run of a shipped config, and where its RL loop's time
//! went per env step, measured inside that one run ([`dgn_core::Timings`]). The target it
//! serves: `overhead_ratio` = wall ÷ (learner + env) ≤ 1.10 with evaluation included.

use std::path::PathBuf;

use dgn_core::{Algo, Silent, Timings};
use envs::TaskKind;
use serde::Serialize;

use crate::train::{resolve_config, ConfigRequest, Flags};

/// What to run.
#[derive(Debug, Clone)]
pub struct TrainBenchSpec {
    pub task: TaskKind,
    pub algo: Algo,
    pub preset: String,
    pub steps: u64,
    pub threads: usize,
    /// Further `key=value` overrides, applied last.
    pub overrides: Vec<(String, String)>,
}

/// One part of the loop.
#[derive(Debug, Clone, Serialize)]
pub struct Part {
    pub name: &'static str,
    pub ms_per_step: f64,
    /// Of the loop's wall time.
    pub share: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct TrainBench {
    pub task: String,
    pub algo: String,
    pub preset: String,
    pub cpu: String,
    pub threads: usize,
    pub steps: u64,
    pub eval_every: u64,
    pub eval_episodes: usize,
    pub wall_ms_per_step: f64,
    pub parts: Vec<Part>,
    pub unaccounted_ms_per_step: f64,
    pub overhead_ratio: f64,
}

/// Pretraining is not part of the loop and would dominate a short bench (IQL's 25k offline
/// updates, IBRL's 100k BC updates): cut to a token length. The loop's cost per step does not
/// depend on how good the pretrained policy is, except through episode lengths.
const SHORT_PRETRAINING: [(&str, &str); 5] = [
    ("iql.offline_updates", "500"),
    ("rft.pretrain_epochs", "1"),
    ("rft.pretrain_epoch_len", "500"),
    ("bc.epochs", "1"),
    ("bc.epoch_len", "500"),
];

pub fn bench_train(spec: &TrainBenchSpec) -> Result<TrainBench, String> {
    if spec.steps == 0 {
        return Err("--steps must be positive".into());
    }
    let mut overrides: Vec<(String, String)> =
        SHORT_PRETRAINING.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    overrides.extend(spec.overrides.iter().cloned());
    let req = ConfigRequest {
        file: None,
        task: Some(spec.task),
        algo: Some(spec.algo),
        preset: Some(spec.preset.clone()),
        flags: Flags { steps: Some(spec.steps), threads: Some(spec.threads), ..Flags::default() },
        overrides,
    };
    let cfg = resolve_config(&req)?;
    let out = scratch_dir();
    let _ = std::fs::remove_dir_all(&out);
    dgn_core::tune_allocator();
    let result = crate::train::run_timed(&cfg, &out, false, &mut Silent);
    let _ = std::fs::remove_dir_all(&out);
    let (_, t) = result?;
    Ok(report(spec, &cfg, &t))
}

fn report(spec: &TrainBenchSpec, cfg: &crate::run_dir::RunConfig, t: &Timings) -> TrainBench {
    let steps = t.steps.max(1) as f64;
    let ms = |d: std::time::Duration| 1e3 * d.as_secs_f64() / steps;
    let wall = t.wall.as_secs_f64().max(1e-12);
    let parts = t
        .parts()
        .into_iter()
        .map(|(name, d)| Part { name, ms_per_step: ms(d), share: d.as_secs_f64() / wall })
        .collect();
    TrainBench {
        task: spec.task.name().to_string(),
        algo: spec.algo.name().to_string(),
        preset: spec.preset.clone(),
        cpu: cpu_model(),
        threads: dgn_core::threads(cfg.threads),
        steps: t.steps,
        eval_every: cfg.eval_every,
        eval_episodes: cfg.eval_episodes,
        wall_ms_per_step: ms(t.wall),
        parts,
        unaccounted_ms_per_step: ms(t.unaccounted()),
        overhead_ratio: t.overhead_ratio(),
    }
}

/// `lscpu`'s model name, from /proc/cpuinfo; every speed figure names its CPU.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

fn scratch_dir() -> PathBuf {
    std::env::temp_dir().join(format!("dgn-bench-train-{}", std::process::id()))
}

/// The table `dgn bench train` prints.
pub fn table(b: &TrainBench) -> String {
    let mut s = format!(
        "{} {} ({} preset), {} steps on {} thread(s), evaluation every {} steps x {} episodes; {}\n",
        b.task, b.algo, b.preset, b.steps, b.threads, b.eval_every, b.eval_episodes, b.cpu
    );
    s += &format!("{:<12} {:>10} {:>7}\n", "part", "ms/step", "share");
    for p in &b.parts {
        s += &format!("{:<12} {:>10.3} {:>6.1}%\n", p.name, p.ms_per_step, 100.0 * p.share);
    }
    let rest = b.unaccounted_ms_per_step;
    s += &format!("{:<12} {:>10.3} {:>6.1}%\n", "(rest)", rest, 100.0 * rest / b.wall_ms_per_step);
    s += &format!("{:<12} {:>10.3}\n", "wall", b.wall_ms_per_step);
    s += &format!("overhead_ratio = wall / (learner + env) = {:.3}\n", b.overhead_ratio);
    s
}
