//! The environment interface the learners see. It knows nothing of MuJoCo: the `envs` crate's
//! robosuite tasks implement it, and so can any other simulator.

/// What one environment step returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Policy observation after the step (`obs_dim` values).
    pub obs: Vec<f32>,
    /// The reward of the step: any finite value. The learners maximise the discounted sum;
    /// nothing reads success from it. The official tasks give a sparse 1 on success and 0
    /// otherwise, which the default demo rule relies on ([`DemoCut`](crate::DemoCut)).
    pub reward: f32,
    /// The episode ended inside the MDP (e.g. success with termination on): do not bootstrap.
    pub terminated: bool,
    /// The episode was cut off from outside (a time limit of the env's own): bootstrap. The
    /// training loop also ends every episode after `horizon` steps.
    pub truncated: bool,
    /// The task is solved after this step. An episode succeeds if any of its steps reports
    /// success; success rates (evaluation, and DGN's shut-off window over the last training
    /// episodes) count such episodes. It does not end the episode: set `terminated` too if
    /// success should.
    pub success: bool,
}

/// What went wrong, for logs and messages; the training loop treats an error by the method
/// that returned it, not by its kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvErrorKind {
    /// A reset could not produce a start state (e.g. no valid object placement).
    Reset,
    /// The simulation diverged (MuJoCo's instability flag, NaNs, a full contact buffer).
    Unstable,
    /// The simulator failed a step for another reason.
    Step,
}

/// An environment failure: the episode (or the start state) cannot be used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnvError {
    /// What kind of failure.
    pub kind: EnvErrorKind,
    /// What happened, for the logs.
    pub message: String,
}

impl EnvError {
    /// An error of `kind`.
    pub fn new(kind: EnvErrorKind, message: impl Into<String>) -> EnvError {
        EnvError { kind, message: message.into() }
    }
    /// A failed reset ([`EnvErrorKind::Reset`]).
    pub fn reset(message: impl Into<String>) -> EnvError {
        EnvError::new(EnvErrorKind::Reset, message)
    }
    /// A diverged simulation ([`EnvErrorKind::Unstable`]).
    pub fn unstable(message: impl Into<String>) -> EnvError {
        EnvError::new(EnvErrorKind::Unstable, message)
    }
    /// Another step failure ([`EnvErrorKind::Step`]).
    pub fn step(message: impl Into<String>) -> EnvError {
        EnvError::new(EnvErrorKind::Step, message)
    }
}

impl std::fmt::Display for EnvError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = match self.kind {
            EnvErrorKind::Reset => "reset failed",
            EnvErrorKind::Unstable => "unstable simulation",
            EnvErrorKind::Step => "step failed",
        };
        write!(f, "{what}: {}", self.message)
    }
}

impl std::error::Error for EnvError {}

/// A continuous-control episodic environment with actions in `[-1, 1]^action_dim`.
///
/// Success is reported by [`Step::success`], not by the reward: an episode succeeds if any of
/// its steps reports it, and that is what evaluations measure. Rewards may be any finite
/// values; demos with other than sparse 0/1 rewards need `demos.cut = "whole"`
/// ([`DemoCut`](crate::DemoCut)).
///
/// Determinism: a run is reproducible exactly when `reset(seed)` and `step` are deterministic
/// functions of the seed and the actions, as the training loop's own randomness is.
///
/// Errors are part of the protocol, so a long run can survive a rare bad start state or a
/// diverging simulation, and stop (keeping its last checkpoint) when they stop being rare: the
/// training loop counts them in `train.csv` and aborts after
/// [`max_consecutive_env_failures`](crate::TrainConfig::max_consecutive_env_failures) in a row.
pub trait Env {
    /// The length of every observation.
    fn obs_dim(&self) -> usize;
    /// The length of every action.
    fn action_dim(&self) -> usize;
    /// Starts a new episode from a seeded random initial state and returns its observation.
    ///
    /// `Err`: no episode starts from this seed. The caller may retry with another seed (the
    /// training loop draws it deterministically from the failed one, see
    /// `retry_seed`, a hash of the failed seed and the attempt).
    fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError>;
    /// Applies one action. Callers must not step a finished episode without a reset.
    ///
    /// `Err`: the episode cannot continue (the simulation diverged or failed). The step yields
    /// no transition; the episode ends there and the next call must be a reset.
    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-D point that must be pushed past x = 1: proves the trait needs no simulator.
    struct Line {
        x: f32,
        t: usize,
    }

    impl Env for Line {
        fn obs_dim(&self) -> usize {
            1
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
            self.x = (seed % 3) as f32 * 0.1;
            self.t = 0;
            Ok(vec![self.x])
        }
        fn step(&mut self, a: &[f32]) -> Result<Step, EnvError> {
            self.x += 0.25 * a[0].clamp(-1.0, 1.0);
            self.t += 1;
            let success = self.x > 1.0;
            Ok(Step {
                obs: vec![self.x],
                reward: success as u8 as f32,
                terminated: success,
                truncated: self.t >= 10,
                success,
            })
        }
    }

    #[test]
    fn a_toy_env_runs_an_episode_through_the_trait() {
        let mut env: Box<dyn Env> = Box::new(Line { x: 0.0, t: 0 });
        assert_eq!(env.reset(1), Ok(vec![0.1]));
        let mut steps = 0;
        let last = loop {
            steps += 1;
            let s = env.step(&[1.0]).unwrap();
            if s.terminated || s.truncated {
                break s;
            }
        };
        assert!(last.success && last.terminated && last.reward == 1.0);
        assert_eq!(steps, 4); // 0.1 + 4 × 0.25 = 1.1 > 1
    }

    #[test]
    fn env_errors_say_what_failed() {
        assert_eq!(EnvError::reset("seed 3").to_string(), "reset failed: seed 3");
        assert_eq!(
            EnvError::unstable("NaN in qacc").to_string(),
            "unstable simulation: NaN in qacc"
        );
        assert_eq!(EnvError::step("bad action").kind, EnvErrorKind::Step);
    }
}
