//! Where a training run's wall time goes, phase by phase, measured inside the one run (machines
//! drift by tens of percent within an hour, so a breakdown pieced together from separate
//! benchmarks misleads). `Instant::now` costs ~20 ns, against milliseconds per step, so every
//! run keeps these: `dgn bench train` prints them, and every run writes them to its
//! `timings.jsonl` ([`TimingsFile`]), so each full-length run is its own breakdown.

use std::path::{Path, PathBuf};
use std::time::Duration;

/// Time spent in the RL loop (step 4 of [`crate::train`]; pretraining and warm-up excluded).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Gradient updates: batch sampling, the learner, its diagnostics.
    pub learner: Duration,
    /// Training env steps and resets.
    pub env: Duration,
    /// The exploration action: the actor's forward pass and the noise (DGN's Σφ(s) included).
    pub acting: Duration,
    /// Evaluation rounds (their own env steps and acting).
    pub evaluation: Duration,
    /// DGN's covariance refits.
    pub dgn: Duration,
    /// Adding finished episodes to the replay.
    pub replay: Duration,
    /// `train.csv` rows, TensorBoard events and the observer's episode report.
    pub logging: Duration,
    /// Checkpoints and the policy written beside them.
    pub checkpoint: Duration,
    /// The whole loop.
    pub wall: Duration,
    /// Env steps the loop took.
    pub steps: u64,
}

impl Timings {
    /// The parts in report order, with their names.
    pub fn parts(&self) -> [(&'static str, Duration); 8] {
        [
            ("learner", self.learner),
            ("env", self.env),
            ("acting", self.acting),
            ("evaluation", self.evaluation),
            ("dgn", self.dgn),
            ("replay", self.replay),
            ("logging", self.logging),
            ("checkpoint", self.checkpoint),
        ]
    }

    /// The loop's time outside every measured part.
    pub fn unaccounted(&self) -> Duration {
        let parts: Duration = self.parts().iter().map(|p| p.1).sum();
        self.wall.saturating_sub(parts)
    }

    /// wall ÷ (learner + env): what the rest of the loop costs on top of the two parts a
    /// training step cannot do without (1.0 = nothing else).
    pub fn overhead_ratio(&self) -> f64 {
        self.wall.as_secs_f64() / (self.learner + self.env).as_secs_f64()
    }
}

/// A run directory's `timings.jsonl`: one line per attempt (a resumed run is a new attempt),
/// rewritten at every checkpoint and at the end, so an attempt killed between checkpoints keeps
/// its breakdown up to the last one. Lines of earlier attempts are kept as they were.
#[derive(Debug)]
pub struct TimingsFile {
    path: PathBuf,
    earlier: String,
    first_step: u64,
}

impl TimingsFile {
    /// The file name in a run directory.
    pub const NAME: &'static str = "timings.jsonl";

    /// The record of the attempt whose loop starts at `first_step` in `run_dir`.
    pub fn open(run_dir: &Path, first_step: u64) -> Self {
        let path = run_dir.join(Self::NAME);
        let mut earlier = std::fs::read_to_string(&path).unwrap_or_default();
        if !earlier.is_empty() && !earlier.ends_with('\n') {
            earlier.push('\n');
        }
        Self { path, earlier, first_step }
    }

    /// The env step this attempt's loop started at.
    pub fn first_step(&self) -> u64 {
        self.first_step
    }

    /// Rewrites this attempt's line (`finished`: the loop reached its last step).
    pub fn write(&self, t: &Timings, finished: bool) -> std::io::Result<()> {
        let line = attempt_line(t, self.first_step, finished);
        std::fs::write(&self.path, format!("{}{line}\n", self.earlier))
    }
}

/// One attempt as a JSON object: seconds per part, the loop's steps and the ratio.
fn attempt_line(t: &Timings, first_step: u64, finished: bool) -> String {
    let mut o = serde_json::Map::new();
    o.insert("first_step".into(), first_step.into());
    o.insert("steps".into(), t.steps.into());
    o.insert("finished".into(), finished.into());
    o.insert("wall_s".into(), t.wall.as_secs_f64().into());
    for (name, d) in t.parts() {
        o.insert(format!("{name}_s"), d.as_secs_f64().into());
    }
    o.insert("unaccounted_s".into(), t.unaccounted().as_secs_f64().into());
    let ratio = t.overhead_ratio();
    o.insert("overhead_ratio".into(), if ratio.is_finite() { ratio.into() } else { ().into() });
    serde_json::Value::Object(o).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timings(learner_ms: u64, env_ms: u64, eval_ms: u64, steps: u64) -> Timings {
        let ms = Duration::from_millis;
        Timings {
            learner: ms(learner_ms),
            env: ms(env_ms),
            evaluation: ms(eval_ms),
            wall: ms(learner_ms + env_ms + eval_ms + 5),
            steps,
            ..Default::default()
        }
    }

    /// An attempt rewrites its own line only; a later attempt appends after it.
    #[test]
    fn each_attempt_keeps_one_line() {
        let dir = std::env::temp_dir().join(format!("dgn-timings-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = TimingsFile::open(&dir, 0);
        first.write(&timings(100, 20, 0, 10), false).unwrap();
        first.write(&timings(800, 100, 60, 50), false).unwrap();
        let second = TimingsFile::open(&dir, 50);
        second.write(&timings(400, 50, 50, 30), true).unwrap();
        let text = std::fs::read_to_string(dir.join(TimingsFile::NAME)).unwrap();
        let lines: Vec<serde_json::Value> =
            text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert_eq!(
            (lines[0]["first_step"].as_u64(), lines[0]["steps"].as_u64()),
            (Some(0), Some(50))
        );
        assert_eq!(lines[0]["finished"], false);
        assert_eq!(lines[1]["first_step"].as_u64(), Some(50));
        assert_eq!(lines[1]["finished"], true);
        assert!((lines[1]["learner_s"].as_f64().unwrap() - 0.4).abs() < 1e-12);
        assert!((lines[1]["unaccounted_s"].as_f64().unwrap() - 0.005).abs() < 1e-12);
        // wall 505 ms over learner + env 450 ms.
        assert!((lines[1]["overhead_ratio"].as_f64().unwrap() - 505.0 / 450.0).abs() < 1e-12);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
