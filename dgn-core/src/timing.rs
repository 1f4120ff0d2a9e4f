//! Where a training run's wall time goes, phase by phase, measured inside the one run (machines
//! drift by tens of percent within an hour, so a breakdown pieced together from separate
//! benchmarks misleads). `Instant::now` costs ~20 ns, against milliseconds per step, so every
//! run keeps these; `dgn bench train` prints them.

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
