//! The robosuite tasks as `dgn_core::Env`s, and robomimic demos as `dgn_core::Trajectory`s, with
//! the official state composition (`env/robosuite_wrapper.py:24-58`): per-frame keys in the
//! wrapper's order (ToolHang puts `object` first), stacked 3 frames newest-first with zero
//! padding (`state_stack: 3`).

use std::path::Path;

use dgn_core::{Env, Step, Trajectory};
use envs::obs::{FrameStack, Obs};
use envs::robomimic::DemoFile;
use envs::{EnvConfig, RobosuiteEnv, TaskKind};

/// Frames per policy state.
pub const STATE_STACK: usize = 3;

/// The per-frame keys, as robomimic names them.
pub fn state_keys(task: TaskKind) -> [&'static str; 4] {
    const ROBOT: [&str; 3] = ["robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos"];
    match task {
        TaskKind::ToolHang => ["object", ROBOT[0], ROBOT[1], ROBOT[2]],
        _ => [ROBOT[0], ROBOT[1], ROBOT[2], "object"],
    }
}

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
/// first success or the horizon; an unstable simulation ends the episode as a time-out.
pub struct TaskEnv {
    env: RobosuiteEnv,
    keys: [&'static str; 4],
    stack: FrameStack,
    frame_dim: usize,
    last: Vec<f32>,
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
        Ok(TaskEnv {
            env,
            keys,
            stack: FrameStack::new(STATE_STACK, frame_dim),
            frame_dim,
            last: Vec::new(),
        })
    }

    pub fn inner(&self) -> &RobosuiteEnv {
        &self.env
    }

    /// Starts episode `seed` as `dgn demos` records one
    /// ([`envs::record::start_recorded_episode`]) and returns its policy state: demo `k` of a
    /// generated file is this episode under the expert.
    pub fn reset_as_recorded(&mut self, seed: u64) -> Result<Vec<f32>, String> {
        envs::record::start_recorded_episode(&mut self.env, seed).map_err(|e| e.to_string())?;
        self.last = self.stack.reset(live_frame(&self.env.observe(), &self.keys));
        Ok(self.last.clone())
    }
}

impl Env for TaskEnv {
    fn obs_dim(&self) -> usize {
        STATE_STACK * self.frame_dim
    }

    fn action_dim(&self) -> usize {
        7
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        // A reset that fails (it does not for the shipped scenes) retries with the next seed
        // rather than aborting a long run.
        let mut s = seed;
        let obs = loop {
            match self.env.reset(s) {
                Ok(o) => break o,
                Err(e) => {
                    eprintln!("warning: reset with seed {s} failed ({e}); trying the next seed");
                    s = s.wrapping_add(1);
                }
            }
        };
        self.last = self.stack.reset(live_frame(&obs, &self.keys));
        self.last.clone()
    }

    fn step(&mut self, action: &[f32]) -> Step {
        let a: Vec<f64> = action.iter().map(|x| *x as f64).collect();
        match self.env.step(&a) {
            Ok(out) => {
                self.last = self.stack.push(live_frame(&out.obs, &self.keys));
                Step {
                    obs: self.last.clone(),
                    reward: out.reward as f32,
                    terminated: out.done && out.success,
                    truncated: out.done && !out.success,
                    success: out.success,
                }
            }
            Err(e) => {
                eprintln!("warning: simulation error, episode ended: {e}");
                Step {
                    obs: self.last.clone(),
                    reward: 0.0,
                    terminated: false,
                    truncated: true,
                    success: false,
                }
            }
        }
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
