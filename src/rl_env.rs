//! The robosuite tasks as `dgn_core::Env`s, and robomimic demos as `dgn_core::Trajectory`s, with
//! the official state composition (`env/robosuite_wrapper.py:24-58`): per-frame keys in the
//! wrapper's order (ToolHang puts `object` first), stacked 3 frames newest-first with zero
//! padding (`state_stack: 3`).

use std::path::Path;

use dgn_core::{Env, EnvError, Step, Trajectory};
use envs::obs::{FrameStack, Obs};
use envs::robomimic::DemoFile;
use envs::{EnvConfig, RobosuiteEnv, StepOutput, TaskKind};

pub use crate::state::{state_keys, STATE_STACK};

/// One frame from live env observations (`object` is robosuite's `object-state`).
fn live_frame(obs: &Obs, keys: &[&str; 4]) -> Vec<f32> {
    let mut out = Vec::new();
    for k in keys {
        let key = if *k == "object" { "object-state" } else { k };
        let v = obs.get(key).unwrap_or_else(|| panic!("env observation lacks {key}"));
        out.extend(v.iter().map(|x| *x as f32));
    }
    out
}

/// A robosuite task with the official RL wrapper's protocol: sparse reward, episode ends at the
/// first success or the horizon. A failed reset, a simulation error and an unstable step are
/// [`EnvError`]s, which the training loop counts and bounds.
pub struct TaskEnv {
    env: RobosuiteEnv,
    keys: [&'static str; 4],
    stack: FrameStack,
    frame_dim: usize,
}

impl TaskEnv {
    pub fn new(task: TaskKind, horizon: usize) -> Result<TaskEnv, String> {
        let mut cfg = EnvConfig::new(task);
        cfg.horizon = horizon;
        cfg.terminate_on_success = true;
        let mut env = RobosuiteEnv::new(cfg).map_err(|e| format!("{task}: {e}"))?;
        let keys = state_keys(task);
        let obs = env.reset(0).map_err(|e| format!("{task}: {e}"))?;
        let frame_dim = live_frame(&obs, &keys).len();
        Ok(TaskEnv { env, keys, stack: FrameStack::new(STATE_STACK, frame_dim), frame_dim })
    }

    pub fn inner(&self) -> &RobosuiteEnv {
        &self.env
    }

    /// The robosuite env, e.g. to render its simulation; stepping it directly would desync
    /// the frame stack.
    pub fn inner_mut(&mut self) -> &mut RobosuiteEnv {
        &mut self.env
    }

    /// Starts episode `seed` as `dgn demos` records one
    /// ([`envs::record::start_recorded_episode`]) and returns its policy state: demo `k` of a
    /// generated file is this episode under the expert.
    pub fn reset_as_recorded(&mut self, seed: u64) -> Result<Vec<f32>, String> {
        envs::record::start_recorded_episode(&mut self.env, seed).map_err(|e| e.to_string())?;
        Ok(self.stack.reset(live_frame(&self.env.observe(), &self.keys)))
    }
}

/// The trait's view of a robosuite step, given its stacked state: an unstable one (which
/// robosuite reports as done) is an error, since its state is no state of the task.
fn step_result(out: &StepOutput, obs: impl FnOnce() -> Vec<f32>) -> Result<Step, EnvError> {
    if out.unstable {
        return Err(EnvError::unstable("MuJoCo flagged the simulation as diverging"));
    }
    Ok(Step {
        obs: obs(),
        reward: out.reward as f32,
        terminated: out.done && out.success,
        truncated: out.done && !out.success,
        success: out.success,
    })
}

impl Env for TaskEnv {
    fn obs_dim(&self) -> usize {
        STATE_STACK * self.frame_dim
    }

    fn action_dim(&self) -> usize {
        7
    }

    fn reset(&mut self, seed: u64) -> Result<Vec<f32>, EnvError> {
        let obs = self.env.reset(seed).map_err(|e| {
            EnvError::reset(format!("{} with seed {seed}: {e}", self.env.config().task))
        })?;
        Ok(self.stack.reset(live_frame(&obs, &self.keys)))
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        let a: Vec<f64> = action.iter().map(|x| *x as f64).collect();
        let out = self.env.step(&a).map_err(|e| EnvError::step(e.to_string()))?;
        let (stack, keys) = (&mut self.stack, &self.keys);
        step_result(&out, || stack.push(live_frame(&out.obs, keys)))
    }
}

/// The first `num` demos of `path` (of mask `filter` if given) as stacked-state trajectories
/// for `task`. Errors name the file and what is wrong.
pub fn load_demos(
    path: &Path,
    task: TaskKind,
    filter: Option<&str>,
    num: usize,
) -> Result<Vec<Trajectory>, String> {
    if num == 0 {
        return Ok(Vec::new());
    }
    let file = DemoFile::open(path).map_err(|e| e.to_string())?;
    let set = file.read_set(filter, Some(num)).map_err(|e| e.to_string())?;
    let names: Vec<String> = set.demos.iter().map(|d| d.name.clone()).collect();
    crate::validate::check(&file, Some(task), Some(&names)).refuse(path, true)?;
    let keys = state_keys(task);
    let mut out = Vec::with_capacity(set.demos.len());
    for d in &set.demos {
        let arrays = keys
            .iter()
            .map(|k| {
                d.obs(k).ok_or_else(|| {
                    format!(
                        "{}: data/{}/obs/{k} is missing (needed for the policy state)",
                        path.display(),
                        d.name
                    )
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let frame_dim: usize = arrays.iter().map(|a| a.cols).sum();
        let mut stack = FrameStack::new(STATE_STACK, frame_dim);
        let mut traj = Trajectory::new(STATE_STACK * frame_dim, d.actions.cols);
        for t in 0..d.len() {
            let frame: Vec<f32> =
                arrays.iter().flat_map(|a| a.row(t).iter().map(|x| *x as f32)).collect();
            let s = if t == 0 { stack.reset(frame) } else { stack.push(frame) };
            let a: Vec<f32> = d.actions.row(t).iter().map(|x| *x as f32).collect();
            traj.push(&s, &a, d.rewards.get(t).copied().unwrap_or(0.0) as f32);
        }
        traj.success = traj.rewards.iter().any(|r| *r >= 1.0);
        out.push(traj);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dgn_core::EnvErrorKind;
    use envs::obs::Obs;

    /// Actions are clamped, so no test action makes MuJoCo diverge; the mapping is tested
    /// directly.
    #[test]
    fn unstable_robosuite_steps_are_errors_and_the_rest_map_to_the_flags() {
        let out = |success, done, unstable| StepOutput {
            obs: Obs::default(),
            reward: success as u8 as f64,
            success,
            done,
            unstable,
        };
        let err = step_result(&out(false, true, true), || unreachable!()).unwrap_err();
        assert_eq!(err.kind, EnvErrorKind::Unstable);
        assert!(err.to_string().starts_with("unstable simulation: "), "{err}");
        let s = step_result(&out(true, true, false), || vec![1.0]).unwrap();
        assert!(s.terminated && !s.truncated && s.success && s.reward == 1.0 && s.obs == [1.0]);
        let s = step_result(&out(false, true, false), Vec::new).unwrap();
        assert!(!s.terminated && s.truncated && !s.success);
        let s = step_result(&out(false, false, false), Vec::new).unwrap();
        assert!(!s.terminated && !s.truncated);
    }
}
