//! A `dgn` run directory's own files: its config (the task beside dgn-core's keys) and the
//! policies kept at its checkpoints.

use std::path::{Path, PathBuf};

use dgn_core::TrainConfig;
use envs::TaskKind;

/// A `dgn` run's config: the robosuite task and dgn-core's [`TrainConfig`], in one TOML file with
/// `task` beside the TrainConfig keys (`configs/*.toml`, and each run directory's
/// `config.toml`). It dereferences to the [`TrainConfig`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The task the env factory builds.
    pub task: TaskKind,
    /// Everything else.
    pub train: TrainConfig,
}

impl std::ops::Deref for RunConfig {
    type Target = TrainConfig;
    fn deref(&self) -> &TrainConfig {
        &self.train
    }
}

impl std::ops::DerefMut for RunConfig {
    fn deref_mut(&mut self) -> &mut TrainConfig {
        &mut self.train
    }
}

impl RunConfig {
    /// Reads a config table: `task` here, every other key (unknown ones are errors naming the key)
    /// as [`TrainConfig`]'s. Not validated: see [`TrainConfig::validate`].
    pub fn from_table(mut doc: toml::Table) -> Result<RunConfig, String> {
        let task = match doc.remove("task") {
            None => return Err("missing field `task`".into()),
            Some(toml::Value::String(t)) => TaskKind::parse(&t).ok_or_else(|| {
                format!("`task` = {t:?}; expected lift, can, square or tool_hang")
            })?,
            Some(v) => return Err(format!("`task` = {v}: expected a string")),
        };
        let train = toml::Value::Table(doc)
            .try_into::<TrainConfig>()
            .map_err(|e: toml::de::Error| e.message().to_string())?;
        Ok(RunConfig { task, train })
    }

    /// Parses and validates TOML.
    pub fn from_toml(text: &str) -> Result<RunConfig, String> {
        let doc: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
        let cfg = RunConfig::from_table(doc)?;
        cfg.train.validate()?;
        Ok(cfg)
    }

    /// The config as a TOML table: `task` and the [`TrainConfig`] keys.
    pub fn to_table(&self) -> toml::Table {
        let mut t = toml::Table::try_from(&self.train).expect("a TrainConfig serialises");
        t.insert("task".into(), toml::Value::String(self.task.name().into()));
        t
    }

    /// `task = "…"`, the line [`to_toml`](Self::to_toml) starts with.
    pub fn task_line(&self) -> String {
        format!("task = {}\n", toml::Value::String(self.task.name().into()))
    }

    /// The TOML form: the `task` line, then the [`TrainConfig`] (as it always was written).
    pub fn to_toml(&self) -> String {
        self.task_line() + &self.train.to_toml()
    }
}

/// Where [`keep_policy`] keeps the policy of step `step`.
pub fn kept_policy_dir(run: &Path, step: u64) -> PathBuf {
    run.join("policies").join(format!("step-{step:09}"))
}

/// Copies `run/policy/` (the policy a checkpoint just wrote) to `run/policies/step-<S>/`, so
/// that `dgn video RUN --checkpoint S` can film it after later checkpoints replace it.
pub fn keep_policy(run: &Path, step: u64) -> Result<PathBuf, String> {
    let (from, to) = (run.join("policy"), kept_policy_dir(run, step));
    let io = |p: &Path| {
        let p = p.display().to_string();
        move |e: std::io::Error| format!("{p}: {e}")
    };
    std::fs::create_dir_all(&to).map_err(io(&to))?;
    for entry in std::fs::read_dir(&from).map_err(io(&from))? {
        let path = entry.map_err(io(&from))?.path();
        if path.is_file() {
            let dest = to.join(path.file_name().expect("a file has a name"));
            std::fs::copy(&path, &dest).map_err(io(&dest))?;
        }
    }
    Ok(to)
}
