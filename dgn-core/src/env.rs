//! The environment interface the learners see. It knows nothing of MuJoCo: the `envs` crate's
//! robosuite tasks implement it, and so can any other simulator.

/// What one environment step returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Policy observation after the step.
    pub obs: Vec<f32>,
    pub reward: f32,
    /// The episode ended inside the MDP (e.g. success with termination on): do not bootstrap.
    pub terminated: bool,
    /// The episode was cut off from outside (horizon, unstable simulation): bootstrap.
    pub truncated: bool,
    /// Task success after this step.
    pub success: bool,
}

/// A continuous-control episodic environment with actions in `[-1, 1]^action_dim`.
pub trait Env {
    fn obs_dim(&self) -> usize;
    fn action_dim(&self) -> usize;
    /// Starts a new episode from a seeded random initial state and returns its observation.
    fn reset(&mut self, seed: u64) -> Vec<f32>;
    /// Applies one action. Callers must not step a finished episode without a reset.
    fn step(&mut self, action: &[f32]) -> Step;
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
        fn reset(&mut self, seed: u64) -> Vec<f32> {
            self.x = (seed % 3) as f32 * 0.1;
            self.t = 0;
            vec![self.x]
        }
        fn step(&mut self, a: &[f32]) -> Step {
            self.x += 0.25 * a[0].clamp(-1.0, 1.0);
            self.t += 1;
            let success = self.x > 1.0;
            Step {
                obs: vec![self.x],
                reward: success as u8 as f32,
                terminated: success,
                truncated: self.t >= 10,
                success,
            }
        }
    }

    #[test]
    fn a_toy_env_runs_an_episode_through_the_trait() {
        let mut env: Box<dyn Env> = Box::new(Line { x: 0.0, t: 0 });
        assert_eq!(env.reset(1), vec![0.1]);
        let mut steps = 0;
        let last = loop {
            steps += 1;
            let s = env.step(&[1.0]);
            if s.terminated || s.truncated {
                break s;
            }
        };
        assert!(last.success && last.terminated && last.reward == 1.0);
        assert_eq!(steps, 4); // 0.1 + 4 × 0.25 = 1.1 > 1
    }
}
