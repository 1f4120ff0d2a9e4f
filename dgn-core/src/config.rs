//! The configuration of a training run: one serde struct, read from TOML, in which every
//! hyper-parameter is a field carrying the official default. Unknown keys are errors.
//!
//! In code, start from [`TrainConfig::default`] (DGN with the official values) or a method's
//! constructor ([`TrainConfig::rlpd`], …) and change fields with the builder methods.
//!
//! Just over 600 lines with its tests, which check every preset against the official values.

use serde::{Deserialize, Serialize};

use crate::bc::BcConfig;
use crate::device::Compute;
use crate::dgn::DgnConfig;
use crate::ibrl::IbrlConfig;
use crate::iql::IqlConfig;
use crate::nets::{NetsConfig, Preset};
use crate::replay::ReplayConfig;
use crate::rft::RftConfig;
use crate::td3::Td3Config;

named_enum! {
    "algorithm";
    /// The learning algorithm. Each is a config of the same loop; the one-line differences:
    pub enum Algo {
        /// TD3 + 5-critic ensemble + 50/50 demo batches, `N(0, 0.1²)` exploration.
        Rlpd = "rlpd",
        /// RLPD exploring with Data-Guided Noise `N(0, Σ_φ(s))` (paper §3).
        Dgn = "dgn",
        /// TD3 that acts and bootstraps with a soft choice between its actor and a frozen BC
        /// policy, by the target critic.
        Ibrl = "ibrl",
        /// TD3 from a BC-pretrained actor, with a ratio-weighted BC term in the actor loss.
        Rft = "rft",
        /// Implicit Q-learning: 25k offline updates on the demos, then online fine-tuning.
        Iql = "iql",
        /// Behaviour cloning only (also IBRL's reference policy).
        Bc = "bc",
    }
}

named_enum! {
    "demo cut";
    /// How the demos enter the replay and the frozen demo buffer (`demos.cut`). DGN's
    /// covariance fit and BC always use every step of every demo.
    #[derive(Default)]
    pub enum DemoCut {
        /// The official rule for sparse 0/1 success rewards: each demo is cut right after its
        /// first step with reward ≥ 1, the end of the task (`rl/replay.py:247-249`). A demo
        /// without such a step is an error that names it.
        #[default]
        FirstReward = "first_reward",
        /// Each demo is kept whole, whatever its rewards (dense, shaped or negative rewards).
        Whole = "whole",
    }
}

/// Which demonstrations to learn from. `dgn-core` uses `num` and `cut`; the environment
/// provider (the `dgn` CLI) reads the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DemoConfig {
    /// A robomimic HDF5 file; empty means the task's default dataset.
    pub path: String,
    /// The first `num` demos in index order (`preload_num_data`).
    pub num: usize,
    /// A `mask/<filter>` name to draw from (e.g. `worse`); empty means all demos.
    pub filter: String,
    /// Where each demo ends in the replay; see [`DemoCut`]. Written only when not the default,
    /// so configs from before the key read and write as they did.
    #[serde(skip_serializing_if = "is_default_cut")]
    pub cut: DemoCut,
}

fn is_default_cut(c: &DemoCut) -> bool {
    *c == DemoCut::default()
}

impl Default for DemoConfig {
    fn default() -> Self {
        Self { path: String::new(), num: 50, filter: String::new(), cut: DemoCut::FirstReward }
    }
}

/// A whole run. [`Default`] is DGN with the official values; the TOML form (see
/// [`from_toml`](Self::from_toml)) must give every field up to `exploration_std` and may leave
/// the rest at their defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// The learning algorithm.
    pub algo: Algo,
    /// The network sizes.
    pub preset: Preset,
    /// The run's seed: every random draw of the run derives from it.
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
    /// Stop the run after this many env failures in a row (failed resets and episodes a step
    /// error ended, e.g. an unstable simulation; an episode without one ends the streak): a rare
    /// failure is counted and skipped, a broken env stops the run at its last checkpoint
    /// instead of filling the replay with junk. An evaluation round applies it to its own
    /// episodes. Default 10.
    #[serde(default = "default_max_consecutive_env_failures")]
    pub max_consecutive_env_failures: u64,
    /// Overrides the preset's actor/critic/BC hidden width (0 keeps the preset's).
    #[serde(default)]
    pub hidden: usize,
    /// Dropout of the TD3 actor's hidden layers: 0 (RLPD, DGN, RFT) or IBRL's 0.5; DGN with 0.5
    /// is the Fig. 4 variant on IBRL's architecture.
    #[serde(default)]
    pub actor_dropout: f64,
    /// Overrides the covariance MLP's width (Fig. 7; 0 keeps 128).
    #[serde(default)]
    pub cov_hidden: usize,
    /// End the run at the first evaluation whose success rate is at least this, as if its
    /// budget were spent (a pilot that asks "how many steps to 80 %?" need not run on); unset:
    /// run to `steps`. Not an official setting: unset, the written config is unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_at_success: Option<f64>,
    /// The demonstrations (`[demos]`).
    #[serde(default)]
    pub demos: DemoConfig,
    /// TD3, the base of RLPD, DGN, IBRL and RFT (`[td3]`).
    #[serde(default)]
    pub td3: Td3Config,
    /// The replay (`[replay]`).
    #[serde(default)]
    pub replay: ReplayConfig,
    /// Data-Guided Noise (`[dgn]`).
    #[serde(default)]
    pub dgn: DgnConfig,
    /// Behaviour cloning, alone or as IBRL's reference (`[bc]`).
    #[serde(default)]
    pub bc: BcConfig,
    /// IBRL (`[ibrl]`).
    #[serde(default)]
    pub ibrl: IbrlConfig,
    /// RFT (`[rft]`).
    #[serde(default)]
    pub rft: RftConfig,
    /// IQL (`[iql]`).
    #[serde(default)]
    pub iql: IqlConfig,
    /// Where the learner trains (`cpu`, `cuda:N`): a property of this start of the run, not of
    /// the run, so it is never read from or written to TOML. A run resumes on any device; on a
    /// GPU the fused learners (CPU code) are replaced by burn's (see [`crate::train`]).
    #[serde(skip)]
    pub device: Compute,
}

/// DGN on robosuite Lift with the official values (`configs/lift_dgn.toml`).
impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            algo: Algo::Dgn,
            preset: Preset::Paper,
            seed: 1,
            steps: 400_000,
            eval_every: 25_000,
            eval_episodes: 100,
            warmup_episodes: 20,
            horizon: 200,
            threads: 0,
            checkpoint_every: 25_000,
            exploration_std: 0.1,
            max_consecutive_env_failures: default_max_consecutive_env_failures(),
            hidden: 0,
            actor_dropout: 0.0,
            cov_hidden: 0,
            stop_at_success: None,
            demos: DemoConfig::default(),
            td3: Td3Config::default(),
            replay: ReplayConfig::default(),
            dgn: DgnConfig::default(),
            bc: BcConfig::default(),
            ibrl: IbrlConfig::default(),
            rft: RftConfig::default(),
            iql: IqlConfig::default(),
            device: Compute::Cpu,
        }
    }
}

/// Builder methods, one per top-level field: `TrainConfig::dgn().steps(20_000).seed(3)`.
macro_rules! setters {
    // A setter whose name differs from the field (`dgn_config` for `dgn`: `dgn()` is taken).
    ($($(#[$m:meta])* $name:ident => $field:ident: $ty:ty,)+) => {
        $(
            $(#[$m])*
            #[must_use]
            pub fn $name(mut self, $field: $ty) -> Self {
                self.$field = $field;
                self
            }
        )+
    };
    ($($(#[$m:meta])* $field:ident: $ty:ty,)+) => {
        $(
            $(#[$m])*
            #[must_use]
            pub fn $field(mut self, $field: $ty) -> Self {
                self.$field = $field;
                self
            }
        )+
    };
}

/// Per-method constructors: the official values of each method, as `configs/lift_<algo>.toml`
/// has them (the budgets and demo counts are Lift's; set your own with the builder methods).
impl TrainConfig {
    /// DGN: RLPD exploring with Data-Guided Noise (the [`Default`]).
    pub fn dgn() -> Self {
        Self::default()
    }

    /// RLPD: TD3 with a 5-critic ensemble and 50/50 demo batches.
    pub fn rlpd() -> Self {
        Self { algo: Algo::Rlpd, ..Self::default() }
    }

    /// IBRL: actor dropout 0.5, main-replay-only batches, a BC policy on 10 demos.
    pub fn ibrl() -> Self {
        Self {
            algo: Algo::Ibrl,
            steps: 1_400_000,
            eval_every: 50_000,
            eval_episodes: 50,
            actor_dropout: 0.5,
            td3: Td3Config { mix_rate: 1.0, ..Td3Config::default() },
            bc: BcConfig { epochs: 10, num_demos: 10, ..BcConfig::default() },
            ..Self::default()
        }
    }

    /// RFT: TD3 from a BC-pretrained actor with a BC term, on 10 demos.
    pub fn rft() -> Self {
        Self {
            algo: Algo::Rft,
            steps: 200_000,
            eval_every: 10_000,
            eval_episodes: 50,
            demos: DemoConfig { num: 10, ..DemoConfig::default() },
            td3: Td3Config { mix_rate: 1.0, ..Td3Config::default() },
            ..Self::default()
        }
    }

    /// IQL: offline updates on 10 demos, then online fine-tuning, no warm-up.
    pub fn iql() -> Self {
        Self {
            algo: Algo::Iql,
            steps: 200_000,
            // Every 5000 steps, as its offline phase evaluates (`train_iql.py:540-545`).
            eval_every: 5_000,
            warmup_episodes: 0,
            demos: DemoConfig { num: 10, ..DemoConfig::default() },
            ..Self::default()
        }
    }

    /// Behaviour cloning on 10 demos (`steps` is informational: `bc.epochs × bc.epoch_len`).
    pub fn bc() -> Self {
        Self {
            algo: Algo::Bc,
            steps: 100_000,
            eval_every: 10_000,
            eval_episodes: 50,
            warmup_episodes: 0,
            demos: DemoConfig { num: 10, ..DemoConfig::default() },
            bc: BcConfig { epochs: 10, num_demos: 10, ..BcConfig::default() },
            ..Self::default()
        }
    }

    /// The constructor of `algo`.
    pub fn for_algo(algo: Algo) -> Self {
        match algo {
            Algo::Dgn => Self::dgn(),
            Algo::Rlpd => Self::rlpd(),
            Algo::Ibrl => Self::ibrl(),
            Algo::Rft => Self::rft(),
            Algo::Iql => Self::iql(),
            Algo::Bc => Self::bc(),
        }
    }

    setters! {
        /// Sets `algo` alone (the method's other values stay; see
        /// [`for_algo`](Self::for_algo)).
        algo: Algo,
        /// Sets `preset`.
        preset: Preset,
        /// Sets `seed`.
        seed: u64,
        /// Sets `steps`.
        steps: u64,
        /// Sets `eval_every`.
        eval_every: u64,
        /// Sets `eval_episodes`.
        eval_episodes: usize,
        /// Sets `warmup_episodes`.
        warmup_episodes: usize,
        /// Sets `horizon`.
        horizon: usize,
        /// Sets `threads`.
        threads: usize,
        /// Sets `checkpoint_every`.
        checkpoint_every: u64,
        /// Sets `exploration_std`.
        exploration_std: f64,
        /// Sets `max_consecutive_env_failures`.
        max_consecutive_env_failures: u64,
        /// Sets `hidden`.
        hidden: usize,
        /// Sets `actor_dropout`.
        actor_dropout: f64,
        /// Sets `cov_hidden`.
        cov_hidden: usize,
        /// Sets `stop_at_success`.
        stop_at_success: Option<f64>,
        /// Sets `device`, where the learner trains.
        device: Compute,
    }

    setters! {
        /// Sets the `[demos]` section.
        demos_config => demos: DemoConfig,
        /// Sets the `[td3]` section.
        td3_config => td3: Td3Config,
        /// Sets the `[replay]` section.
        replay_config => replay: ReplayConfig,
        /// Sets the `[bc]` section.
        bc_config => bc: BcConfig,
        /// Sets the `[dgn]` section.
        dgn_config => dgn: DgnConfig,
        /// Sets the `[ibrl]` section.
        ibrl_config => ibrl: IbrlConfig,
        /// Sets the `[rft]` section.
        rft_config => rft: RftConfig,
        /// Sets the `[iql]` section.
        iql_config => iql: IqlConfig,
    }

    /// Sets `demos.num`, the demos the run learns from.
    #[must_use]
    pub fn num_demos(mut self, num: usize) -> Self {
        self.demos.num = num;
        self
    }

    /// Sets `demos.cut`, how demos end in the replay.
    #[must_use]
    pub fn demo_cut(mut self, cut: DemoCut) -> Self {
        self.demos.cut = cut;
        self
    }
}

fn default_max_consecutive_env_failures() -> u64 {
    10
}

impl TrainConfig {
    /// Whether the run trains a BC policy first: BC itself, and IBRL without `ibrl.bc_run`.
    pub fn trains_bc(&self) -> bool {
        self.algo == Algo::Bc || (self.algo == Algo::Ibrl && self.ibrl.bc_run.is_empty())
    }

    /// The longest episode the run's envs must allow: the task horizon, or BC's longer
    /// evaluation episodes ([`BcConfig::eval_horizon`]) when the run trains BC. Training and
    /// RL evaluation still end their episodes at `horizon`.
    pub fn env_horizon(&self) -> usize {
        if self.trains_bc() {
            self.horizon.max(self.bc.eval_horizon)
        } else {
            self.horizon
        }
    }

    /// Parses TOML, naming the offending key on error, and [validates](Self::validate) it.
    pub fn from_toml(text: &str) -> Result<TrainConfig, String> {
        let cfg: TrainConfig = toml::from_str(text).map_err(|e| e.to_string())?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The networks for an env's dimensions: the preset, with `hidden` applied.
    pub fn nets(&self, obs_dim: usize, action_dim: usize) -> NetsConfig {
        let mut nets = NetsConfig::preset(self.preset, obs_dim, action_dim);
        if self.hidden > 0 {
            nets.actor.hidden = self.hidden;
            nets.critic.hidden = self.hidden;
            nets.bc.hidden = self.hidden;
        }
        if self.cov_hidden > 0 {
            nets.cov.hidden = self.cov_hidden;
        }
        nets.actor.dropout = self.actor_dropout;
        nets.bc.dropout = self.bc.dropout;
        nets
    }

    /// The TOML form, which [`from_toml`](Self::from_toml) reads back.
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
        need(
            self.stop_at_success.is_none_or(|t| t > 0.0 && t <= 1.0),
            "stop_at_success",
            "in (0, 1] (or unset)",
        );
        need(self.max_consecutive_env_failures > 0, "max_consecutive_env_failures", "> 0");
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
            self.algo == Algo::Rlpd || self.demos.num > 0,
            "demos.num",
            "> 0 for dgn, ibrl, rft, iql and bc (they learn from the demos)",
        );
        need((0.0..1.0).contains(&self.actor_dropout), "actor_dropout", "in [0, 1)");
        need((0.0..1.0).contains(&self.bc.dropout), "bc.dropout", "in [0, 1)");
        let trains_bc = self.trains_bc();
        need(!trains_bc || self.bc.epochs > 0, "bc.epochs", "> 0");
        need(!trains_bc || self.bc.eval_horizon > 0, "bc.eval_horizon", "> 0");
        need(!trains_bc || self.bc.epoch_len > 0, "bc.epoch_len", "> 0");
        need(self.bc.batch_size > 0, "bc.batch_size", "> 0");
        need(self.bc.grad_clip > 0.0, "bc.grad_clip", "> 0");
        need(self.ibrl.beta >= 0.0, "ibrl.beta", "≥ 0");
        need(self.rft.bc_coef >= 0.0, "rft.bc_coef", "≥ 0");
        need(self.iql.batch_size > 0, "iql.batch_size", "> 0");
        need(self.iql.update_every > 0, "iql.update_every", "> 0");
        need(self.iql.expectile > 0.0 && self.iql.expectile < 1.0, "iql.expectile", "in (0, 1)");
        need(self.iql.weight_clip > 0.0, "iql.weight_clip", "> 0");
        need(self.iql.actor_grad_clip >= 0.0, "iql.actor_grad_clip", "≥ 0 (0 = no clip)");
        need(self.iql.log_std_min < self.iql.log_std_max, "iql.log_std_min", "< iql.log_std_max");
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
        assert_eq!(c.max_consecutive_env_failures, 10);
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
        let e = TrainConfig::from_toml(&format!("{MINIMAL}\nactor_dropout = 1.0")).unwrap_err();
        assert!(e.contains("`actor_dropout` must be in [0, 1)"), "{e}");
        let e = TrainConfig::from_toml(&format!("{MINIMAL}\n[bc]\nepochz = 2")).unwrap_err();
        assert!(e.contains("epochz"), "{e}");
        let e = TrainConfig::from_toml(&format!("{MINIMAL}\nmax_consecutive_env_failures = 0"))
            .unwrap_err();
        assert!(e.contains("`max_consecutive_env_failures` must be > 0"), "{e}");
        let e = TrainConfig::from_toml(&format!("{MINIMAL}\nmax_consecutive_env_failures = -1"))
            .unwrap_err();
        assert!(e.contains("max_consecutive_env_failures"), "{e}");
        let bc = MINIMAL.replace("\"dgn\"", "\"bc\"");
        let e = TrainConfig::from_toml(&format!("{bc}\n[bc]\nepochs = 0")).unwrap_err();
        assert!(e.contains("`bc.epochs` must be > 0"), "{e}");
    }

    #[test]
    fn constructors_are_valid_and_builders_set_fields() {
        for &algo in Algo::ALL {
            let c = TrainConfig::for_algo(algo);
            assert_eq!(c.algo, algo);
            c.validate().unwrap();
            assert_eq!(TrainConfig::from_toml(&c.to_toml()).unwrap(), c);
        }
        let c = TrainConfig::rlpd().steps(7).seed(9).horizon(30).num_demos(3).preset(Preset::Cpu);
        assert_eq!((c.algo, c.steps, c.seed, c.horizon, c.demos.num), (Algo::Rlpd, 7, 9, 30, 3));
        assert_eq!(c.preset, Preset::Cpu);
    }

    /// The device is chosen per start of a run: never written, and refused as a key.
    #[test]
    fn the_device_is_no_key_of_a_config() {
        let c = TrainConfig::from_toml(MINIMAL).unwrap();
        assert_eq!(c.device, Compute::Cpu);
        let gpu = c.clone().device(Compute::Cuda(1));
        assert!(!gpu.to_toml().contains("device"), "{}", gpu.to_toml());
        assert_eq!(TrainConfig::from_toml(&gpu.to_toml()).unwrap(), c);
        let e = TrainConfig::from_toml(&format!("{MINIMAL}\ndevice = \"cuda\"")).unwrap_err();
        assert!(e.contains("device"), "{e}");
    }

    #[test]
    fn the_demo_cut_is_a_key_written_only_when_not_the_default() {
        let c = TrainConfig::from_toml(MINIMAL).unwrap();
        assert_eq!(c.demos.cut, DemoCut::FirstReward);
        assert!(!c.to_toml().contains("\ncut = "), "{}", c.to_toml());
        let whole =
            TrainConfig::from_toml(&format!("{MINIMAL}\n[demos]\ncut = \"whole\"")).unwrap();
        assert_eq!(whole.demos.cut, DemoCut::Whole);
        assert_eq!(TrainConfig::from_toml(&whole.to_toml()).unwrap(), whole);
        let e = TrainConfig::from_toml(&format!("{MINIMAL}\n[demos]\ncut = \"last\"")).unwrap_err();
        assert!(e.contains("first_reward") && e.contains("whole"), "{e}");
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
