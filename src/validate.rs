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
    let mut problems = Problems(Vec::new());
    let names = match demos {
        Some(d) => d.to_vec(),
        None => match f.demos() {
            Ok(d) if d.is_empty() => {
                problems.add("data", "holds no demo_<k> groups", Blocks::Both);
                Vec::new()
            }
            Ok(d) => d,
            Err(e) => {
                problems.add(&e.path, e.message, Blocks::Both);
                Vec::new()
            }
        },
    };
    let mut physics = None;
    let env_args = match f.attr_string("data", "env_args").ok().map(|a| serde_json::from_str(&a)) {
        Some(Ok(v)) => Some(v),
        Some(Err(e)) => {
            problems.add("data@env_args", format!("is not JSON: {e}"), Blocks::Both);
            None
        }
        None => None,
    };
    if let Some(v) = &env_args {
        match envs::env::physics_of_env_args(v) {
            Ok(p) => physics = p,
            Err(e) => problems.add("data@env_args", e, Blocks::Replay),
        }
    }
    let task = match (stated_task(f, env_args.as_ref()), task) {
        (Stated::Task(t), Some(given)) if t != given => {
            let msg = format!("names env {:?} ({t}), but the task is {given}", t.env_name());
            problems.add("data@env_args", msg, Blocks::Both);
            Some(given)
        }
        (Stated::Task(t), _) => Some(t),
        (Stated::Wrong { at, message }, given) => {
            problems.add(&at, message, Blocks::Both);
            given
        }
        // The caller knows the task; only metadata that is wrong (not absent) is a problem.
        (Stated::Nothing { .. }, Some(given)) => Some(given),
        (Stated::Nothing { looked_at }, None) => {
            let msg = format!("cannot tell the task (looked at {looked_at}); pass --task");
            problems.add("data", msg, Blocks::Both);
            None
        }
    };
    let state_len =
        task.and_then(|t| envs::env::load_scene(&EnvConfig::new(t)).ok()).map(|m| m.state_len());
    for name in &names {
        check_demo(f, name, task, state_len, &mut problems);
    }
    Check { task, physics, problems: problems.0 }
}

/// What a file says of its task.
enum Stated {
    Task(TaskKind),
    /// It names something wrong (an unsupported env, JSON that does not parse) at `at`.
    Wrong {
        at: String,
        message: String,
    },
    /// It says nothing; `looked_at` lists where we looked.
    Nothing {
        looked_at: String,
    },
}

/// The task of a demo file, from robomimic's `data@env_args` JSON (already parsed, if the file has
/// it), robosuite's `data@env`, or an IBRL-style `env_cfg.json` beside the file.
fn stated_task(f: &DemoFile, env_args: Option<&serde_json::Value>) -> Stated {
    let named = |at: &str, name: &str| match TaskKind::parse(name) {
        Some(t) => Stated::Task(t),
        None => Stated::Wrong { at: at.into(), message: format!("names unsupported env {name:?}") },
    };
    let mut looked_at = Vec::new();
    if let Some(v) = env_args {
        if let Some(name) = v.get("env_name").and_then(|n| n.as_str()) {
            return named("data@env_args", name);
        }
        looked_at.push("data@env_args (no env_name)");
    }
    if let Ok(name) = f.attr_string("data", "env") {
        return named("data@env", &name);
    }
    looked_at.push("data@env");
    let cfg = f.path().with_file_name("env_cfg.json");
    if let Ok(text) = std::fs::read_to_string(&cfg) {
        let at = cfg.display().to_string();
        let v: serde_json::Value = match serde_json::from_str(&text) {
            Ok(v) => v,
            Err(e) => return Stated::Wrong { at, message: format!("not JSON: {e}") },
        };
        return match v.get("env_name").and_then(|n| n.as_str()) {
            Some(name) => named(&at, name),
            None => Stated::Wrong { at, message: "expected a string key \"env_name\"".into() },
        };
    }
    looked_at.push("env_cfg.json beside the file");
    Stated::Nothing { looked_at: looked_at.join(", ") }
}

/// The problems found so far.
struct Problems(Vec<Problem>);

impl Problems {
    fn add(&mut self, at: &str, message: impl Into<String>, blocks: Blocks) {
        self.0.push(Problem { at: at.to_string(), message: message.into(), blocks });
    }

    /// A problem at `at` if `a` holds a NaN or an infinity, naming the first one.
    fn non_finite(&mut self, at: &str, a: &Array2, blocks: Blocks) {
        if let Some((r, c, v)) = a.first_non_finite() {
            self.add(at, format!("row {r}, column {c} is {v} (not finite)"), blocks);
        }
    }
}

fn check_demo(
    f: &DemoFile,
    name: &str,
    task: Option<TaskKind>,
    state_len: Option<usize>,
    problems: &mut Problems,
) {
    let g = format!("data/{name}");
    let at = format!("{g}/actions");
    let actions = match f.array(&at) {
        Ok(a) => a,
        Err(e) => return problems.add(&e.path, e.message, Blocks::Both),
    };
    let t = actions.rows;
    if actions.cols != 7 {
        problems.add(
            &at,
            format!("has shape ({t}, {}); expected (T, 7)", actions.cols),
            Blocks::Both,
        );
    }
    if t == 0 {
        problems.add(&at, "is empty: a zero-length demo", Blocks::Both);
    }
    problems.non_finite(&at, &actions, Blocks::Both);
    if let Some((i, v)) =
        actions.data.iter().enumerate().find(|(_, v)| v.is_finite() && !(-1.0..=1.0).contains(*v))
    {
        let (r, c) = (i / actions.cols.max(1), i % actions.cols.max(1));
        problems.add(
            &at,
            format!(
                "row {r}, column {c} is {v}, outside [-1, 1] (robosuite's raw demos store unclipped \
                 deltas; training refuses them)"
            ),
            Blocks::Training,
        );
    }
    let at = format!("{g}/states");
    match f.array(&at) {
        Err(e) => problems.add(&e.path, e.message, Blocks::Both),
        Ok(states) => {
            if states.rows < t {
                let msg =
                    format!("has {} rows but actions has {t} (one state per action)", states.rows);
                problems.add(&at, msg, Blocks::Both);
            }
            if let (Some(n), Some(task)) = (state_len, task) {
                if states.cols != n {
                    let msg = format!(
                        "has {} columns, but a {task} state [time, qpos, qvel] has {n}",
                        states.cols
                    );
                    problems.add(&at, msg, Blocks::Both);
                }
            }
            problems.non_finite(&at, &states, Blocks::Both);
        }
    }
    for key in ["rewards", "dones"] {
        let at = format!("{g}/{key}");
        if !f.has(&at) {
            continue;
        }
        match f.array(&at) {
            Err(e) => problems.add(&e.path, e.message, Blocks::Training),
            Ok(a) => {
                if a.cols != 1 || a.rows != t {
                    let msg = format!("has shape ({}, {}); expected ({t},)", a.rows, a.cols);
                    problems.add(&at, msg, Blocks::Training);
                }
                problems.non_finite(&at, &a, Blocks::Training);
            }
        }
    }
    if !f.has(&format!("{g}/obs")) {
        let msg = "is missing (training reads the policy state from it; robomimic's \
                   dataset_states_to_obs.py adds obs to raw robosuite demos)";
        problems.add(&format!("{g}/obs"), msg, Blocks::Training);
    } else if let Some(task) = task {
        for key in crate::state::state_keys(task) {
            let at = format!("{g}/obs/{key}");
            if !f.has(&at) {
                let msg = "is missing (training reads it for the policy state)";
                problems.add(&at, msg, Blocks::Training);
                continue;
            }
            match f.array(&at) {
                Err(e) => problems.add(&e.path, e.message, Blocks::Training),
                Ok(a) => {
                    if a.rows != t {
                        let msg = format!("has {} rows but actions has {t}", a.rows);
                        problems.add(&at, msg, Blocks::Training);
                    }
                    problems.non_finite(&at, &a, Blocks::Training);
                }
            }
        }
    }
    let at = format!("{g}@model_file");
    match f.attr_string(&g, "model_file") {
        Err(e) => problems.add(
            &e.path,
            format!("{} (replay rebuilds the scene from it)", e.message),
            Blocks::Replay,
        ),
        Ok(xml) => {
            if let Err(e) = envs::foreign::adapt(&xml, &envs::env::assets_dir(), &at) {
                problems.add(&at, format!("does not parse as a MuJoCo model: {e}"), Blocks::Replay);
            }
        }
    }
}
