//! `dgn replay`: open-loop replay of every demo in a robosuite or robomimic HDF5 file against its
//! recorded states (and observations, where the file has them).

use std::collections::BTreeMap;
use std::path::Path;

use envs::robomimic::{Array2, DemoFile};
use envs::{EnvConfig, PhysicsOrder, RobosuiteEnv, TaskKind};

#[derive(Debug, Clone, serde::Serialize)]
pub struct DemoReplay {
    pub name: String,
    pub steps: usize,
    pub max_qpos_err: f64,
    pub max_obs_err: BTreeMap<String, f64>,
    /// Every recorded observation key that was not compared at every step, and why: one our env
    /// does not produce, or one with fewer rows than the demo has states (compared on those rows
    /// only).
    pub not_compared: BTreeMap<String, String>,
    pub recorded_success: bool,
    pub replayed_success: bool,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct FileReplay {
    pub file: String,
    /// The physics order replayed in: `fast` or `robosuite`.
    pub physics: String,
    pub max_qpos_err: f64,
    pub demos: Vec<DemoReplay>,
}

/// Replays every demo with robomimic's `reset_to` semantics from its first state and the file's
/// `model_file`, in `physics` order if given, else the order the file records (dgn-rs demos),
/// else robosuite's own (robosuite's and robomimic's files). A file with a problem that blocks
/// replay (see [`crate::validate`]) is refused before anything runs.
pub fn replay_file(
    path: &Path,
    task: Option<TaskKind>,
    physics: Option<PhysicsOrder>,
) -> Result<FileReplay, String> {
    let f = DemoFile::open(path).map_err(|e| e.to_string())?;
    let check = crate::validate::check(&f, task, None);
    check.refuse(path, false)?;
    let task = check.task.ok_or_else(|| format!("{}: cannot tell the task", path.display()))?;
    let physics = physics.or(check.physics).unwrap_or(PhysicsOrder::Robosuite);
    let cfg = EnvConfig {
        horizon: usize::MAX,
        terminate_on_success: false,
        physics,
        ..EnvConfig::new(task)
    };
    let mut env = RobosuiteEnv::new(cfg).map_err(|e| e.to_string())?;
    let demos = f.demos().map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for name in demos {
        let g = format!("data/{name}");
        let states = start_demo(&f, &mut env, &name)?;
        let actions = f.array(&format!("{g}/actions")).map_err(|e| e.to_string())?;
        let mut not_compared = BTreeMap::new();
        // robomimic's key set (`object` is robosuite's `object-state`), as `dgn demos` writes it
        // and robomimic's `dataset_states_to_obs.py` does.
        let ours = env.observe_robomimic().map_err(|e| e.to_string())?;
        let (obs_keys, foreign): (Vec<String>, Vec<String>) = f
            .members(&format!("{g}/obs"))
            .unwrap_or_default()
            .into_iter()
            .partition(|k| ours.get(k).is_some());
        for k in foreign {
            not_compared.insert(k, format!("not an observation of dgn-rs's {task} env"));
        }
        let obs_data: Vec<_> = obs_keys
            .iter()
            .map(|k| f.array(&format!("{g}/obs/{k}")).map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?;
        for (k, rec) in obs_keys.iter().zip(&obs_data) {
            if rec.rows < states.rows {
                let why = format!(
                    "{} rows for the demo's {} states: compared on the first {} only",
                    rec.rows, states.rows, rec.rows
                );
                not_compared.insert(k.clone(), why);
            }
        }
        let mut max_obs_err: BTreeMap<String, f64> =
            obs_keys.iter().map(|k| (k.clone(), 0.0)).collect();
        let mut compare_obs = |env: &mut RobosuiteEnv, t: usize| -> Result<(), String> {
            if !obs_data.iter().any(|rec| t < rec.rows) {
                return Ok(());
            }
            // robomimic stores obs regenerated from each state (fresh kinematics), under its keys.
            let o = env.observe_robomimic().map_err(|e| e.to_string())?;
            for (k, rec) in obs_keys.iter().zip(&obs_data) {
                if t >= rec.rows {
                    continue;
                }
                let ours = o.get(k).expect("key filtered above");
                if ours.len() != rec.cols {
                    return Err(format!(
                        "{}: {g}/obs/{k} has {} columns, ours {}",
                        path.display(),
                        rec.cols,
                        ours.len()
                    ));
                }
                let e = ours.iter().zip(rec.row(t)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                let m = max_obs_err.get_mut(k).expect("key present");
                *m = m.max(e);
            }
            Ok(())
        };
        compare_obs(&mut env, 0)?;
        let nq = env.model().nq();
        let (mut max_qpos_err, mut replayed_success) = (0.0f64, false);
        // states[t] precedes actions[t]; compare while a recorded successor exists.
        let steps = actions.rows.min(states.rows - 1).max(1);
        for t in 0..steps {
            let s = env.step(actions.row(t)).map_err(|e| e.to_string())?;
            replayed_success |= s.success;
            if t + 1 < states.rows {
                let ours = env.state();
                let e = ours[1..1 + nq]
                    .iter()
                    .zip(&states.row(t + 1)[1..1 + nq])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                max_qpos_err = max_qpos_err.max(e);
                compare_obs(&mut env, t + 1)?;
            }
        }
        let mut recorded_success = false;
        for t in 0..states.rows {
            recorded_success |= env.success_of_state(states.row(t)).map_err(|e| e.to_string())?;
        }
        out.push(DemoReplay {
            name,
            steps,
            max_qpos_err,
            max_obs_err,
            not_compared,
            recorded_success,
            replayed_success,
        });
    }
    let max_qpos_err = out.iter().map(|d| d.max_qpos_err).fold(0.0, f64::max);
    Ok(FileReplay {
        file: path.display().to_string(),
        physics: physics.name().to_string(),
        max_qpos_err,
        demos: out,
    })
}

/// Resets `env` to demo `name`'s first state under the demo's own `model_file`, as robomimic's
/// `reset_to` does (for `dgn replay` and `dgn video`), and returns its states.
pub fn start_demo(f: &DemoFile, env: &mut RobosuiteEnv, name: &str) -> Result<Array2, String> {
    let g = format!("data/{name}");
    let states = f.array(&format!("{g}/states")).map_err(|e| e.to_string())?;
    let xml = f.attr_string(&g, "model_file").map_err(|e| e.to_string())?;
    let origin = format!("{}:{g}@model_file", f.path().display());
    env.reset_to(states.row(0), Some((&xml, &origin))).map_err(|e| e.to_string())?;
    Ok(states)
}
