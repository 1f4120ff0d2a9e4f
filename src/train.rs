//! `dgn train`: resolves a run's config (an embedded or given TOML file plus command-line
//! overrides), loads the demos, and runs `dgn_core::train` on the robosuite task.

use std::path::{Path, PathBuf};

use dgn_core::advanced::set_toml_key;
use dgn_core::report::{EpisodeRow, EvalRow, Summary};
use dgn_core::{Algo, Observer, TrainConfig};
use envs::TaskKind;

/// A `dgn` run's config: the robosuite task and dgn-core's [`TrainConfig`], in one TOML file with
/// `task` beside the TrainConfig keys (`configs/*.toml`, and each run directory's
/// `config.toml`). It dereferences to the [`TrainConfig`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The task the env factory builds.
    pub task: TaskKind,
    /// Everything else.
    pub train: TrainConfig,
}

impl std::ops::Deref for RunConfig {
    type Target = TrainConfig;
    fn deref(&self) -> &TrainConfig {
        &self.train
    }
}

impl std::ops::DerefMut for RunConfig {
    fn deref_mut(&mut self) -> &mut TrainConfig {
        &mut self.train
    }
}

impl RunConfig {
    /// Reads a config table: `task` here, every other key (unknown ones are errors naming the key)
    /// as [`TrainConfig`]'s. Not validated: see [`TrainConfig::validate`].
    pub fn from_table(mut doc: toml::Table) -> Result<RunConfig, String> {
        let task = match doc.remove("task") {
            None => return Err("missing field `task`".into()),
            Some(toml::Value::String(t)) => TaskKind::parse(&t).ok_or_else(|| {
                format!("`task` = {t:?}; expected lift, can, square or tool_hang")
            })?,
            Some(v) => return Err(format!("`task` = {v}: expected a string")),
        };
        let train = toml::Value::Table(doc)
            .try_into::<TrainConfig>()
            .map_err(|e: toml::de::Error| e.message().to_string())?;
        Ok(RunConfig { task, train })
    }

    /// Parses and validates TOML.
    pub fn from_toml(text: &str) -> Result<RunConfig, String> {
        let doc: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
        let cfg = RunConfig::from_table(doc)?;
        cfg.train.validate()?;
        Ok(cfg)
    }

    /// `task = "…"`, the line [`to_toml`](Self::to_toml) starts with.
    pub fn task_line(&self) -> String {
        format!("task = {}\n", toml::Value::String(self.task.name().into()))
    }

    /// The TOML form: the `task` line, then the [`TrainConfig`] (as it always was written).
    pub fn to_toml(&self) -> String {
        self.task_line() + &self.train.to_toml()
    }
}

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
    /// `(dotted key, value)` overrides, applied in order.
    pub overrides: Vec<(String, String)>,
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
    let mut doc: toml::Table = toml::from_str(&text).map_err(|e| format!("{origin}: {e}"))?;
    let mut overrides = req.overrides.clone();
    if req.file.is_some() {
        // Explicit --task/--algo/--preset change a given file too.
        if let Some(t) = req.task {
            overrides.insert(0, ("task".into(), format!("\"{}\"", t.name())));
        }
        if let Some(a) = req.algo {
            overrides.insert(0, ("algo".into(), format!("\"{}\"", a.name())));
        }
        if let Some(p) = &req.preset {
            overrides.insert(0, ("preset".into(), format!("\"{p}\"")));
        }
    }
    for (k, v) in &overrides {
        set_toml_key(&mut doc, k, v).map_err(|e| format!("override {k}={v}: {e}"))?;
    }
    let cfg = RunConfig::from_table(doc).map_err(|e| {
        let mut msg = format!("{origin} (with overrides): {e}");
        if e.starts_with("missing field") {
            msg += &format!(
                "; a config file needs the top-level keys {} (every other key has the official \
                 default); start from a shipped config such as configs/lift_dgn_cpu.toml",
                required_keys().join(", ")
            );
        }
        msg
    })?;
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

/// `iql pretraining: 5000/25000 updates (20 %), 41.3/s, eta 0:08:04`: a long phase's progress
/// line where no bar shows (a sweep's log, Slurm, `nohup`).
pub fn pretrain_progress(
    phase: &str,
    done: usize,
    total: usize,
    elapsed: std::time::Duration,
) -> String {
    let rate = done as f64 / elapsed.as_secs_f64().max(1e-9);
    let eta =
        std::time::Duration::from_secs_f64(total.saturating_sub(done) as f64 / rate.max(1e-9));
    format!(
        "{phase} pretraining: {done}/{total} updates ({:.0} %), {rate:.1}/s, eta {}",
        100.0 * done as f64 / total.max(1) as f64,
        clock(eta)
    )
}

/// A progress bar over env steps with the recent training success and the last evaluation.
pub struct ProgressObserver {
    bar: Option<indicatif::ProgressBar>,
    /// The task, for the bar's prefix.
    task: Option<TaskKind>,
    last_eval: Option<EvalRow>,
    /// The first evaluation at ≥ 80 % success and the wall time since the start when it came.
    first_80: Option<(u64, std::time::Duration)>,
    started: std::time::Instant,
    recent: f64,
    noise: String,
    /// Print each evaluation as a line.
    pub print_evals: bool,
    /// Films evaluations (`--video-every`).
    videos: Option<crate::video::EvalVideos>,
    /// The run directory whose policy is kept at each checkpoint (`--keep-policies`).
    keep_policies: Option<PathBuf>,
    /// A long phase (IQL's offline updates, RFT's pretraining, BC's epochs) seen without a
    /// visible bar: its name, start, and when its last progress line was printed.
    phase: Option<(String, std::time::Instant, std::time::Instant)>,
    /// How often such a phase prints a progress line (30 s; a log file then shows it is alive).
    pub progress_every: std::time::Duration,
}

impl ProgressObserver {
    pub fn new(show_bar: bool) -> Self {
        let bar = show_bar.then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {pos}/{len} steps {per_sec} {elapsed_precise} eta {eta} | {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b
        });
        Self {
            bar,
            task: None,
            last_eval: None,
            first_80: None,
            started: std::time::Instant::now(),
            recent: 0.0,
            noise: String::new(),
            print_evals: true,
            videos: None,
            keep_policies: None,
            phase: None,
            progress_every: std::time::Duration::from_secs(30),
        }
    }

    /// Keeps a copy of run `run`'s policy at each checkpoint: see [`keep_policy`].
    pub fn keeping_policies(mut self, run: &Path) -> Self {
        self.keep_policies = Some(run.to_path_buf());
        self
    }

    /// Films evaluations with `videos`.
    pub fn with_videos(mut self, videos: crate::video::EvalVideos) -> Self {
        self.videos = Some(videos);
        self
    }

    /// Names `task` in the bar's prefix.
    pub fn with_task(mut self, task: TaskKind) -> Self {
        self.task = Some(task);
        self
    }

    fn refresh(&self) {
        if let Some(b) = &self.bar {
            let eval = self
                .last_eval
                .as_ref()
                .map(|e| format!("eval {:.0}% @ {}", 100.0 * e.success_rate, e.step))
                .unwrap_or_default();
            let first = self
                .first_80
                .map(|(step, t)| format!(" | first ≥ 80% @ {step} after {}", clock(t)))
                .unwrap_or_default();
            b.set_message(format!(
                "train success (last 10) {:.0}% | {} | {eval}{first}",
                100.0 * self.recent,
                self.noise
            ));
        }
    }

    fn line(&self, s: String) {
        match &self.bar {
            // A hidden bar (output not a terminal, e.g. a log file) drops its println.
            Some(b) if !b.is_hidden() => b.println(s),
            _ => eprintln!("{s}"),
        }
    }
}

impl Observer for ProgressObserver {
    fn started(&mut self, cfg: &TrainConfig, from_step: u64) {
        self.started = std::time::Instant::now();
        if let Some(b) = &self.bar {
            b.set_length(cfg.steps);
            b.set_position(from_step);
            let task = self.task.map(|t| format!("{} ", t.name())).unwrap_or_default();
            b.set_prefix(format!("{task}{} seed {}", cfg.algo.name(), cfg.seed));
        }
        if from_step > 0 {
            self.line(format!("resuming at step {from_step}"));
        }
    }

    fn pretrain(&mut self, phase: &str, done: usize, total: usize) {
        if let Some(b) = self.bar.as_ref().filter(|b| !b.is_hidden()) {
            b.set_message(format!("{phase} pretraining {done}/{total} updates"));
            return;
        }
        let now = std::time::Instant::now();
        let (name, start, last) = match self.phase.take() {
            Some(p) if p.0 == phase => p,
            // The first report of a phase: its clock starts at the previous report's updates.
            _ => (phase.to_string(), now, now),
        };
        if now.duration_since(last) >= self.progress_every && done > 0 {
            self.line(pretrain_progress(&name, done, total, now.duration_since(start)));
            self.phase = Some((name, start, now));
        } else {
            self.phase = Some((name, start, last));
        }
    }

    fn pretrain_eval(&mut self, phase: &str, row: &EvalRow) {
        if self.print_evals {
            self.line(format!(
                "{phase} pretraining, update {:>6}: success {:>5.1}% over {} episodes",
                row.step,
                100.0 * row.success_rate,
                row.episodes
            ));
        }
    }

    fn warmup(&mut self, done: usize, total: usize) {
        if let Some(b) = &self.bar {
            b.set_message(format!("warm-up episode {done}/{total}"));
        }
    }

    fn episode(&mut self, row: &EpisodeRow) {
        self.recent = row.recent_success;
        use dgn_core::report::NoiseUsed;
        self.noise = match row.noise {
            NoiseUsed::Dgn => "noise: DGN".to_string(),
            NoiseUsed::DgnShutOff => "noise: DGN off (0.1 N(0,I))".to_string(),
            NoiseUsed::Gaussian => "noise: 0.1 N(0,I)".to_string(),
            NoiseUsed::IbrlRl | NoiseUsed::IbrlBc => {
                format!("BC actions {:.0}%", 100.0 * row.bc_share.unwrap_or(0.0))
            }
            NoiseUsed::Policy => "policy samples".to_string(),
        };
        if let Some(b) = &self.bar {
            b.set_position(row.step);
        }
        self.refresh();
    }

    fn eval(&mut self, row: &EvalRow) {
        if self.print_evals {
            let errors = match row.env_errors {
                0 => String::new(),
                n => format!(", {n} env errors"),
            };
            self.line(format!(
                "eval step {:>7}: success {:>5.1}% over {} episodes (mean length {:.0}{errors})",
                row.step,
                100.0 * row.success_rate,
                row.episodes,
                row.mean_length
            ));
        }
        if row.success_rate >= 0.8 && self.first_80.is_none() {
            let t = self.started.elapsed();
            self.first_80 = Some((row.step, t));
            self.line(format!(
                "first evaluation at ≥ 80% success: step {} after {}",
                row.step,
                clock(t)
            ));
        }
        self.last_eval = Some(row.clone());
        self.refresh();
    }

    fn eval_policy(&mut self, step: u64, policy: &dgn_core::Policy, seeds: &[u64]) {
        let Some(videos) = self.videos.as_mut().filter(|v| v.due(step)) else { return };
        match videos.record(step, policy, seeds) {
            Ok((gif, episodes)) => {
                let wins = episodes.iter().filter(|e| e.success).count();
                self.line(format!(
                    "video of step {step}: {} ({wins}/{} successes)",
                    gif.display(),
                    episodes.len()
                ));
            }
            // A video is not worth a run: say so once and stop filming.
            Err(e) => {
                self.line(format!("warning: no more evaluation videos: {e}"));
                self.videos = None;
            }
        }
    }

    fn checkpoint(&mut self, step: u64, _dir: &Path) {
        if let Some(run) = &self.keep_policies {
            if let Err(e) = keep_policy(run, step) {
                self.line(format!("warning: no more kept policies: {e}"));
                self.keep_policies = None;
            }
        }
    }

    fn env_error(&mut self, during: &str, error: &dgn_core::EnvError) {
        self.line(format!("warning: {during}: {error} (counted in train.csv)"));
    }

    fn note(&mut self, msg: &str) {
        self.line(format!("note: {msg}"));
    }
}

impl Drop for ProgressObserver {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}

/// Where [`keep_policy`] keeps the policy of step `step`.
pub fn kept_policy_dir(run: &Path, step: u64) -> PathBuf {
    run.join("policies").join(format!("step-{step:09}"))
}

/// Copies `run/policy/` (the policy a checkpoint just wrote) to `run/policies/step-<S>/`, so
/// that `dgn video RUN --checkpoint S` can film it after later checkpoints replace it.
pub fn keep_policy(run: &Path, step: u64) -> Result<PathBuf, String> {
    let (from, to) = (run.join("policy"), kept_policy_dir(run, step));
    let io = |p: &Path| {
        let p = p.display().to_string();
        move |e: std::io::Error| format!("{p}: {e}")
    };
    std::fs::create_dir_all(&to).map_err(io(&to))?;
    for entry in std::fs::read_dir(&from).map_err(io(&from))? {
        let path = entry.map_err(io(&from))?.path();
        if path.is_file() {
            let dest = to.join(path.file_name().expect("a file has a name"));
            std::fs::copy(&path, &dest).map_err(io(&dest))?;
        }
    }
    Ok(to)
}

/// `h:mm:ss`.
pub(crate) fn clock(t: std::time::Duration) -> String {
    let s = t.as_secs();
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_long_phase_reports_rate_and_eta() {
        let line = pretrain_progress("iql", 5000, 25_000, Duration::from_secs(100));
        assert_eq!(line, "iql pretraining: 5000/25000 updates (20 %), 50.0/s, eta 0:06:40");
    }

    #[test]
    fn without_a_bar_progress_lines_are_spaced() {
        let mut o = ProgressObserver::new(false);
        o.progress_every = Duration::from_secs(3600);
        o.pretrain("rft", 500, 50_000);
        o.pretrain("rft", 1000, 50_000);
        // Within the interval: the phase keeps its first report's clock and prints nothing.
        let (name, start, last) = o.phase.clone().unwrap();
        assert_eq!((name.as_str(), start), ("rft", last));
        o.progress_every = Duration::ZERO;
        std::thread::sleep(Duration::from_millis(2));
        o.pretrain("rft", 1500, 50_000);
        let (_, start2, last2) = o.phase.clone().unwrap();
        assert!(start2 == start && last2 > last, "a line was printed and the clock moved on");
        o.pretrain("bc", 500, 1000);
        assert_eq!(o.phase.as_ref().unwrap().0, "bc", "a new phase restarts the clock");
    }
}
