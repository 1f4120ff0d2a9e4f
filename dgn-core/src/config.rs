//! The configuration of a training run: one serde struct, read from TOML, in which every
//! hyper-parameter is a field carrying the official default. Unknown keys are errors.

use serde::{Deserialize, Serialize};

use crate::dgn::DgnConfig;
use crate::exploration::NoiseKind;
use crate::nets::{NetPreset, NetsConfig};
use crate::replay::ReplayConfig;
use crate::td3::Td3Config;

/// The learning algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// TD3 + critic ensemble + 50/50 demo batches, isotropic `N(0, 0.1²)` exploration.
    Rlpd,
    /// RLPD with Data-Guided Noise (paper §3).
    Dgn,
}

impl Algo {
    pub fn name(self) -> &'static str {
        match self {
            Algo::Rlpd => "rlpd",
            Algo::Dgn => "dgn",
        }
    }

    pub fn parse(s: &str) -> Result<Algo, String> {
        match s {
            "rlpd" => Ok(Algo::Rlpd),
            "dgn" => Ok(Algo::Dgn),
            _ => Err(format!("unknown algorithm {s:?}; expected rlpd or dgn")),
        }
    }

    pub fn noise(self) -> NoiseKind {
        match self {
            Algo::Rlpd => NoiseKind::Gaussian,
            Algo::Dgn => NoiseKind::Dgn,
        }
    }
}

/// Network sizes, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The official sizes (3×1024 actor and critics).
    Paper,
    /// 3×256 actor and critics, for 2-core CPUs (see [`NetsConfig::cpu`]).
    Cpu,
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Cpu => "cpu",
        }
    }

    pub fn parse(s: &str) -> Result<Preset, String> {
        match s {
            "paper" => Ok(Preset::Paper),
            "cpu" => Ok(Preset::Cpu),
            _ => Err(format!("unknown preset {s:?}; expected paper or cpu")),
        }
    }

    pub fn nets(self, obs_dim: usize, action_dim: usize) -> NetsConfig {
        match self {
            Preset::Paper => NetsConfig::preset(NetPreset::Paper, obs_dim, action_dim),
            Preset::Cpu => NetsConfig::preset(NetPreset::Cpu, obs_dim, action_dim),
        }
    }
}

/// Which demonstrations to learn from. `dgn-core` uses only `num`; the environment provider
/// (the `dgn` CLI) reads the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DemoConfig {
    /// A robomimic HDF5 file; empty means the task's default dataset.
    pub path: String,
    /// The first `num` demos in index order (`preload_num_data`).
    pub num: usize,
    /// A `mask/<filter>` name to draw from (e.g. `worse`); empty means all demos.
    pub filter: String,
}

impl Default for DemoConfig {
    fn default() -> Self {
        Self { path: String::new(), num: 50, filter: String::new() }
    }
}

/// A whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Task name, interpreted by the environment provider.
    pub task: String,
    pub algo: Algo,
    pub preset: Preset,
    pub seed: u64,
    /// Env-step budget (`num_train_step`); warm-up steps are not counted.
    pub steps: u64,
    /// Evaluate every this many env steps (`log_per_step`), and at step 0.
    pub eval_every: u64,
    /// Evaluation episodes (`num_eval_episode`).
    pub eval_episodes: usize,
    /// Random-action episodes before training (`num_warm_up_episode`).
    pub warmup_episodes: usize,
    /// Env horizon (`episode_length`).
    pub horizon: usize,
    /// Worker threads for the tensor backend and evaluation; 0 = all cores.
    pub threads: usize,
    /// Write a checkpoint at the first episode end after this many env steps since the last.
    pub checkpoint_every: u64,
    /// Std of the isotropic exploration noise (RLPD; the fork's fixed `BasicGaussian` 0.1).
    pub exploration_std: f64,
    /// Overrides the preset's actor/critic hidden width (0 keeps the preset's).
    #[serde(default)]
    pub hidden: usize,
    #[serde(default)]
    pub demos: DemoConfig,
    #[serde(default)]
    pub td3: Td3Config,
    #[serde(default)]
    pub replay: ReplayConfig,
    #[serde(default)]
    pub dgn: DgnConfig,
}

impl TrainConfig {
    /// Parses TOML, naming the offending key on error.
    pub fn from_toml(text: &str) -> Result<TrainConfig, String> {
        let cfg: TrainConfig = toml::from_str(text).map_err(|e| e.to_string())?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The networks for an env's dimensions: the preset, with `hidden` applied.
    pub fn nets(&self, obs_dim: usize, action_dim: usize) -> NetsConfig {
        let mut nets = self.preset.nets(obs_dim, action_dim);
        if self.hidden > 0 {
            nets.actor.hidden = self.hidden;
            nets.critic.hidden = self.hidden;
            nets.bc.hidden = self.hidden;
        }
        nets
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serialises")
    }

    /// Range checks that serde cannot express.
    pub fn validate(&self) -> Result<(), String> {
        let mut errs = Vec::new();
        let mut need = |ok: bool, key: &str, want: &str| {
            if !ok {
                errs.push(format!("`{key}` must be {want}"));
            }
        };
        need(self.steps > 0, "steps", "> 0");
        need(self.eval_every > 0, "eval_every", "> 0");
        need(self.horizon > 0, "horizon", "> 0");
        need(self.checkpoint_every > 0, "checkpoint_every", "> 0");
        need(self.exploration_std >= 0.0, "exploration_std", "≥ 0");
        need(self.td3.batch_size > 0, "td3.batch_size", "> 0");
        need(self.td3.update_every > 0, "td3.update_every", "> 0");
        need(self.td3.num_critic_update > 0, "td3.num_critic_update", "> 0");
        need(
            (1..=5).contains(&self.td3.target_subset),
            "td3.target_subset",
            "between 1 and the ensemble size (5)",
        );
        need((0.0..=1.0).contains(&self.td3.mix_rate), "td3.mix_rate", "in [0, 1]");
        need(self.td3.tau > 0.0 && self.td3.tau <= 1.0, "td3.tau", "in (0, 1]");
        need(self.replay.capacity_episodes > 0, "replay.capacity_episodes", "> 0");
        need(self.replay.n_step > 0, "replay.n_step", "> 0");
        need((0.0..=1.0).contains(&self.replay.gamma), "replay.gamma", "in [0, 1]");
        need(self.dgn.update_every > 0, "dgn.update_every", "> 0");
        need(self.dgn.batch_size > 0, "dgn.batch_size", "> 0");
        need(
            self.algo != Algo::Dgn || self.demos.num > 0,
            "demos.num",
            "> 0 for DGN (it fits the demos)",
        );
        need(
            self.td3.mix_rate >= 1.0 || self.demos.num > 0,
            "demos.num",
            "> 0 when td3.mix_rate < 1 (the demo buffer would be empty)",
        );
        if errs.is_empty() {
            Ok(())
        } else {
            Err(errs.join("; "))
        }
    }
}

/// Sets a dotted `key` (e.g. `td3.tau`) of a TOML document to `value`, parsed as a TOML value
/// when it is one and taken as a string otherwise. For command-line overrides.
pub fn set_toml_key(doc: &mut toml::Table, key: &str, value: &str) -> Result<(), String> {
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").expect("parsed key"),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("bad config key {key:?}"));
    }
    let mut table = doc;
    for p in &parts[..parts.len() - 1] {
        table = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()))
            .as_table_mut()
            .ok_or_else(|| format!("config key {key:?}: `{p}` is not a table"))?;
    }
    table.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
        task = "lift"
        algo = "dgn"
        preset = "cpu"
        seed = 1
        steps = 1000
        eval_every = 500
        eval_episodes = 10
        warmup_episodes = 20
        horizon = 200
        threads = 1
        checkpoint_every = 500
        exploration_std = 0.1
    "#;

    #[test]
    fn defaults_are_the_official_values_and_round_trip() {
        let c = TrainConfig::from_toml(MINIMAL).unwrap();
        assert_eq!(c.td3, Td3Config::default());
        assert_eq!((c.td3.tau, c.td3.actor_lr, c.td3.batch_size), (0.01, 1e-4, 256));
        assert_eq!((c.td3.num_critic_update, c.td3.update_every, c.td3.target_subset), (5, 2, 2));
        assert_eq!((c.replay.capacity_episodes, c.replay.n_step, c.replay.gamma), (1000, 3, 0.99));
        assert_eq!((c.dgn.update_every, c.dgn.lr, c.dgn.weight_decay), (1000, 3e-4, 3e-2));
        assert_eq!((c.dgn.batch_size, c.dgn.epochs, c.dgn.shutoff_window), (128, 2, 10));
        assert_eq!(TrainConfig::from_toml(&c.to_toml()).unwrap(), c);
    }

    #[test]
    fn bad_configs_name_the_key() {
        let e = TrainConfig::from_toml(&format!("{MINIMAL}\nstepz = 3")).unwrap_err();
        assert!(e.contains("stepz"), "{e}");
        let e = TrainConfig::from_toml(&format!("{MINIMAL}\n[td3]\ntau = \"x\"")).unwrap_err();
        assert!(e.contains("tau"), "{e}");
        let e = TrainConfig::from_toml(&MINIMAL.replace("steps = 1000", "steps = 0")).unwrap_err();
        assert!(e.contains("`steps` must be > 0"), "{e}");
        let e = TrainConfig::from_toml(&MINIMAL.replace("\"dgn\"", "\"sac\"")).unwrap_err();
        assert!(e.contains("sac"), "{e}");
    }

    #[test]
    fn dotted_overrides() {
        let mut doc: toml::Table = toml::from_str(MINIMAL).unwrap();
        set_toml_key(&mut doc, "td3.tau", "0.005").unwrap();
        set_toml_key(&mut doc, "demos.path", "/tmp/x.hdf5").unwrap();
        set_toml_key(&mut doc, "seed", "7").unwrap();
        let c: TrainConfig = doc.clone().try_into().unwrap();
        assert_eq!((c.td3.tau, c.seed), (0.005, 7));
        assert_eq!(c.demos.path, "/tmp/x.hdf5");
        assert!(set_toml_key(&mut doc, "seed.x", "1").unwrap_err().contains("not a table"));
    }
}
