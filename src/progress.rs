//! What `dgn train` and sweep runs show as they go: a bar over env steps, or progress lines
//! where no bar shows.

use std::path::{Path, PathBuf};

use dgn_core::report::{EpisodeRow, EvalRow};
use dgn_core::{Observer, TrainConfig};
use envs::TaskKind;

use crate::run_dir::keep_policy;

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

/// `h:mm:ss`.
pub fn clock(t: std::time::Duration) -> String {
    let s = t.as_secs();
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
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
