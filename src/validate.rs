//! Whether a demo file can be used, and for what: one set of checks behind `dgn inspect` (which
//! lists every problem), `dgn replay` and training (which refuse a file with a problem that
//! blocks them, naming the dataset, row and column).

use std::path::Path;

use envs::robomimic::{Array2, DemoFile};
use envs::{EnvConfig, PhysicsOrder, TaskKind};

/// What a problem stops the file from being used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Blocks {
    Training,
    Replay,
    Both,
}

impl Blocks {
    pub fn training(self) -> bool {
        self != Blocks::Replay
    }
    pub fn replay(self) -> bool {
        self != Blocks::Training
    }
}

/// One thing wrong with a file, at an HDF5 location (`data/demo_3/actions`, `data@env_args`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Problem {
    pub at: String,
    pub message: String,
    pub blocks: Blocks,
}

/// Everything the checks found.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Check {
    /// The task the file is for (given, or from its metadata), if known.
    pub task: Option<TaskKind>,
    /// The physics order recorded in `data@env_args` by dgn-rs, if any.
    pub physics: Option<PhysicsOrder>,
    pub problems: Vec<Problem>,
}

impl Check {
    /// The problems that block training (`training`) or replay, as one error naming the file.
    pub fn refuse(&self, path: &Path, training: bool) -> Result<(), String> {
        let blocking: Vec<&Problem> = self
            .problems
            .iter()
            .filter(|p| if training { p.blocks.training() } else { p.blocks.replay() })
            .collect();
        if blocking.is_empty() {
            return Ok(());
        }
        let what = if training { "train on" } else { "replay" };
        let mut msg = format!("{}: cannot {what} this file:", path.display());
        for p in blocking {
            msg += &format!("\n  {}: {}", p.at, p.message);
        }
        msg += &format!("\n(`dgn inspect {}` lists every problem)", path.display());
        Err(msg)
    }
}

/// Checks `demos` of `f` (all demos when `None`) for `task` (else the task the file names).
/// Never fails: what cannot be read is itself a problem.
pub fn check(f: &DemoFile, task: Option<TaskKind>, demos: Option<&[String]>) -> Check {
    let mut out = Check { task, physics: None, problems: Vec::new() };
    let mut problem = |at: &str, message: String, blocks: Blocks| {
        out.problems.push(Problem { at: at.to_string(), message, blocks })
    };
    let names = match demos {
        Some(d) => d.to_vec(),
        None => match f.demos() {
            Ok(d) if d.is_empty() => {
                problem("data", "holds no demo_<k> groups".into(), Blocks::Both);
                Vec::new()
            }
            Ok(d) => d,
            Err(e) => {
                problem(&e.path, e.message, Blocks::Both);
                Vec::new()
            }
        },
    };
    if let Ok(args) = f.attr_string("data", "env_args") {
        match envs::env::physics_of_env_args(&args) {
            Ok(p) => out.physics = p,
            // detect_task below reports unparsable JSON.
            Err(e) if e.contains("not JSON") => {}
            Err(e) => {
                problem("data@env_args", without_prefix(&e, "data@env_args "), Blocks::Replay)
            }
        }
    }
    let prefix = format!("{}: ", f.path().display());
    let task = match (crate::replay::detect_task(f), task) {
        (Ok(t), Some(given)) if t != given => {
            let msg = format!("names env {:?} ({t}), but the task is {given}", t.env_name());
            problem("data@env_args", msg, Blocks::Both);
            Some(given)
        }
        (Ok(t), _) => Some(t),
        // The caller knows the task; only metadata that is wrong (not absent) is a problem.
        (Err(e), Some(given)) => {
            if !e.contains("cannot tell the task") {
                let (at, msg) = located(&without_prefix(&e, &prefix));
                problem(&at, msg, Blocks::Both);
            }
            Some(given)
        }
        (Err(e), None) => {
            let (at, msg) = located(&without_prefix(&e, &prefix));
            problem(&at, msg, Blocks::Both);
            None
        }
    };
    out.task = task;
    let state_len =
        task.and_then(|t| envs::env::load_scene(&EnvConfig::new(t)).ok()).map(|m| m.state_len());
    for name in &names {
        check_demo(f, name, task, state_len, &mut out.problems);
    }
    out
}

/// Splits a [`crate::replay::detect_task`] message into (location, message).
fn located(msg: &str) -> (String, String) {
    for at in ["data@env_args", "data@env"] {
        if let Some(rest) = msg.strip_prefix(&format!("{at} ")) {
            return (at.to_string(), rest.to_string());
        }
    }
    match msg.split_once(": ") {
        Some((file, rest)) if file.ends_with("env_cfg.json") => {
            (file.to_string(), rest.to_string())
        }
        _ => ("data".to_string(), msg.to_string()),
    }
}

fn without_prefix(s: &str, prefix: &str) -> String {
    s.strip_prefix(prefix).unwrap_or(s).to_string()
}

/// The first non-finite entry of `a` as (row, column).
fn first_non_finite(a: &Array2) -> Option<(usize, usize, f64)> {
    let cols = a.cols.max(1);
    a.data.iter().position(|v| !v.is_finite()).map(|i| (i / cols, i % cols, a.data[i]))
}

fn check_demo(
    f: &DemoFile,
    name: &str,
    task: Option<TaskKind>,
    state_len: Option<usize>,
    problems: &mut Vec<Problem>,
) {
    let g = format!("data/{name}");
    let mut problem = |at: String, message: String, blocks: Blocks| {
        problems.push(Problem { at, message, blocks })
    };
    let finite =
        |at: &str, a: &Array2, blocks: Blocks, problem: &mut dyn FnMut(String, String, Blocks)| {
            if let Some((r, c, v)) = first_non_finite(a) {
                problem(at.to_string(), format!("row {r}, column {c} is {v} (not finite)"), blocks);
            }
        };
    let at = format!("{g}/actions");
    let actions = match f.array(&at) {
        Ok(a) => a,
        Err(e) => return problem(e.path, e.message, Blocks::Both),
    };
    let t = actions.rows;
    if actions.cols != 7 {
        problem(
            at.clone(),
            format!("has shape ({t}, {}); expected (T, 7)", actions.cols),
            Blocks::Both,
        );
    }
    if t == 0 {
        problem(at.clone(), "is empty: a zero-length demo".into(), Blocks::Both);
    }
    finite(&at, &actions, Blocks::Both, &mut problem);
    if let Some((i, v)) =
        actions.data.iter().enumerate().find(|(_, v)| v.is_finite() && !(-1.0..=1.0).contains(*v))
    {
        let (r, c) = (i / actions.cols.max(1), i % actions.cols.max(1));
        problem(
            at.clone(),
            format!(
                "row {r}, column {c} is {v}, outside [-1, 1] (robosuite's raw demos store unclipped \
                 deltas; training refuses them)"
            ),
            Blocks::Training,
        );
    }
    let at = format!("{g}/states");
    match f.array(&at) {
        Err(e) => problem(e.path, e.message, Blocks::Both),
        Ok(states) => {
            if states.rows < t {
                let msg =
                    format!("has {} rows but actions has {t} (one state per action)", states.rows);
                problem(at.clone(), msg, Blocks::Both);
            }
            if let (Some(n), Some(task)) = (state_len, task) {
                if states.cols != n {
                    let msg = format!(
                        "has {} columns, but a {task} state [time, qpos, qvel] has {n}",
                        states.cols
                    );
                    problem(at.clone(), msg, Blocks::Both);
                }
            }
            finite(&at, &states, Blocks::Both, &mut problem);
        }
    }
    for key in ["rewards", "dones"] {
        let at = format!("{g}/{key}");
        if !f.has(&at) {
            continue;
        }
        match f.array(&at) {
            Err(e) => problem(e.path, e.message, Blocks::Training),
            Ok(a) => {
                if a.cols != 1 || a.rows != t {
                    let msg = format!("has shape ({}, {}); expected ({t},)", a.rows, a.cols);
                    problem(at.clone(), msg, Blocks::Training);
                }
                finite(&at, &a, Blocks::Training, &mut problem);
            }
        }
    }
    if !f.has(&format!("{g}/obs")) {
        let msg = "is missing (training reads the policy state from it; robomimic's \
                   dataset_states_to_obs.py adds obs to raw robosuite demos)";
        problem(format!("{g}/obs"), msg.into(), Blocks::Training);
    } else if let Some(task) = task {
        for key in crate::rl_env::state_keys(task) {
            let at = format!("{g}/obs/{key}");
            if !f.has(&at) {
                let msg = "is missing (training reads it for the policy state)";
                problem(at, msg.into(), Blocks::Training);
                continue;
            }
            match f.array(&at) {
                Err(e) => problem(e.path, e.message, Blocks::Training),
                Ok(a) => {
                    if a.rows != t {
                        let msg = format!("has {} rows but actions has {t}", a.rows);
                        problem(at.clone(), msg, Blocks::Training);
                    }
                    finite(&at, &a, Blocks::Training, &mut problem);
                }
            }
        }
    }
    let at = format!("{g}@model_file");
    match f.attr_string(&g, "model_file") {
        Err(e) => problem(
            e.path,
            format!("{} (replay rebuilds the scene from it)", e.message),
            Blocks::Replay,
        ),
        Ok(xml) => {
            if let Err(e) = envs::foreign::adapt(&xml, &envs::env::assets_dir(), &at) {
                problem(at, format!("does not parse as a MuJoCo model: {e}"), Blocks::Replay);
            }
        }
    }
}
