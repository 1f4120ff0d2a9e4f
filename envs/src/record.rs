//! Recording demonstrations in robomimic's format from any policy acting on a [`RobosuiteEnv`].

use crate::obs::Obs;
use crate::robomimic::{Array2, Demo};
use crate::sim::SimResult;
use crate::RobosuiteEnv;

/// How episodes are cut into demos.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordConfig {
    /// Env steps kept after the first success (human demos end a little after it).
    pub steps_after_success: usize,
    /// Give up on an episode after this many env steps.
    pub max_steps: usize,
}

/// How a recorded episode began: what its demo stores to replay it.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedStart {
    /// The episode's model as robosuite XML (the demo's `model_file`).
    pub model_file: String,
    /// The flattened state the episode was started from (the demo's `states[0]`).
    pub state: Vec<f64>,
}

/// Starts episode `seed` the way robosuite's `DataCollectionWrapper` starts every recorded
/// episode (wrappers/data_collection_wrapper.py:56-78 in robosuite 1.4.1): a randomised
/// `env.reset(seed)`, then its `model_file` and flattened state are saved, the env is rebuilt from
/// that XML (controller at the nominal pose), `sim.reset()`, the saved state set and `forward()`.
/// That is exactly what robomimic's `reset_to(states[0], model_file)` later does
/// ([`ReplayStart::robomimic`](crate::ReplayStart::robomimic)), so an episode started here replays
/// open-loop bit for bit from the returned state. It is the state that was *set*, not the one
/// read back after `forward()`: MuJoCo normalises free-joint quaternions in `qpos` there, which
/// is not idempotent in floating point (a second pass moves them by an ulp, and the resting
/// objects' contact solve turns that into ~1e-3 in qvel at the first step).
pub fn start_recorded_episode(env: &mut RobosuiteEnv, seed: u64) -> SimResult<RecordedStart> {
    env.reset(seed)?;
    let model_file = env.model_file()?;
    let state = env.state();
    env.reset_to(&state, Some((&model_file, "the recorded episode's model_file")))?;
    Ok(RecordedStart { model_file, state })
}

/// Rolls out `policy` from [`start_recorded_episode`] and returns the episode as a robomimic demo
/// if it succeeded, else `None`. Observations are stored as robomimic's `dataset_states_to_obs.py`
/// stores them: its key set ([`RobosuiteEnv::observe_robomimic`]), recomputed from each state;
/// the episode itself is unchanged by the recording. `dones` follows its `done_mode=2`: 1 on success and at the last step.
pub fn record_episode(
    env: &mut RobosuiteEnv,
    seed: u64,
    name: &str,
    cfg: RecordConfig,
    policy: &mut dyn FnMut(&RobosuiteEnv) -> [f64; 7],
) -> SimResult<Option<Demo>> {
    let start = start_recorded_episode(env, seed)?;
    let (mut states, mut actions, mut rewards, mut dones) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut obs: Vec<Obs> = vec![env.observe_robomimic()?];
    let mut success_at = None;
    let mut t = 0;
    loop {
        let a = policy(env).map(|x| x.clamp(-1.0, 1.0));
        states.push(if t == 0 { start.state.clone() } else { env.state() });
        let out = env.step(&a)?;
        actions.push(a);
        obs.push(env.observe_robomimic()?);
        rewards.push(out.reward);
        dones.push(out.success as u8 as f64);
        t += 1;
        if out.success && success_at.is_none() {
            success_at = Some(t);
        }
        let finished = success_at.is_some_and(|s| t >= s + cfg.steps_after_success);
        if out.unstable || finished || t >= cfg.max_steps || (out.done && !out.success) {
            break;
        }
    }
    if success_at.is_none() {
        return Ok(None);
    }
    *dones.last_mut().expect("at least one step") = 1.0;
    let keys: Vec<String> = obs[0].keys().map(String::from).collect();
    let table = |rows: &[Obs], key: &str| -> Array2 {
        let cols = rows[0].get(key).map_or(0, <[f64]>::len);
        Array2 {
            rows: rows.len(),
            cols,
            data: rows.iter().flat_map(|o| o.get(key).unwrap_or(&[]).to_vec()).collect(),
        }
    };
    let (before, after) = (&obs[..t], &obs[1..]);
    Ok(Some(Demo {
        name: name.to_string(),
        states: Array2 { rows: t, cols: states[0].len(), data: states.concat() },
        actions: Array2 { rows: t, cols: 7, data: actions.concat() },
        rewards,
        dones,
        obs: keys.iter().map(|k| (k.clone(), table(before, k))).collect(),
        next_obs: keys.iter().map(|k| (k.clone(), table(after, k))).collect(),
        model_file: Some(start.model_file),
    }))
}
