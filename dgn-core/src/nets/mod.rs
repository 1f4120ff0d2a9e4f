//! The networks of DGN and its baselines, as burn modules. Each has an `XConfig` (burn `Config`,
//! serde-serialisable) whose `init(&device)` builds the module; exact-output tests with constant
//! initialisers sit beside each.
//!
//! | net | layers | official source |
//! |---|---|---|
//! | [`Actor`] | `[Linear → Dropout → ReLU]×3 → Linear → tanh` | `FcActor`, `rl/actor.py` |
//! | [`CriticEnsemble`] | 5 × `[Linear → LayerNorm → ReLU]×3 → Linear(1)`, batched | `MultiFcQ`, `rl/critic.py` |
//! | [`CovMlp`] | `[Linear(128) → ReLU → Dropout(0.5)]×2 → Linear(d(d+1)/2)` | `LearnedCov`, `learned_cov.py` |
//! | [`GlobalCov`] | one learned `d(d+1)/2` vector | `global_cov_mat` |
//! | [`BcPolicy`] | the actor's shape | `StateBcPolicy`, `bc/bc_policy.py` |
//! | [`GaussianActor`] | `[Linear → ReLU]×3 →` (`Linear → tanh` mean, `Linear` log-std ∈ [−20, 2]) | `IQLFcActor`, `rl/iql_agent.py` |
//!
//! [`NetsConfig::paper`] has exactly the official sizes, [`NetsConfig::cpu`] smaller ones for
//! 2-core machines.

mod actor;
mod cov;
mod critic;
mod gaussian_actor;

pub use actor::{dropout_mask_values, dropout_masks, Actor, ActorConfig, BcPolicy, BcPolicyConfig};
pub use cov::{CovMlp, CovMlpConfig, GlobalCov, GlobalCovConfig, NoiseCovariance};
pub use critic::{
    choose_subset, CriticEnsemble, CriticEnsembleConfig, EnsembleLinear, EnsembleLinearConfig,
};
pub use gaussian_actor::{GaussianActor, GaussianActorConfig};

use burn::config::Config;
use burn::nn::Initializer;

/// PyTorch's default `nn.Linear` initialisation, `U(±1/√fan_in)` for weights and biases
/// (`kaiming_uniform_(a=√5)`; burn's `KaimingUniform` bound is `gain·√(3/fan_in)`).
pub fn torch_default_init() -> Initializer {
    Initializer::KaimingUniform { gain: 1.0 / 3f64.sqrt(), fan_out_only: false }
}

named_enum! {
    "preset";
    /// Which network sizes to use.
    pub enum Preset {
        /// Exactly the official sizes ([`NetsConfig::paper`]: 3×1024 actor and critics).
        Paper = "paper",
        /// Narrower actor, critic and BC nets for CPU runs ([`NetsConfig::cpu`]: 3×256).
        Cpu = "cpu",
    }
}

/// Every network of a run.
#[derive(Config, Debug, PartialEq)]
pub struct NetsConfig {
    /// The TD3 actor.
    pub actor: ActorConfig,
    /// The critic ensemble.
    pub critic: CriticEnsembleConfig,
    /// DGN's state-conditioned covariance MLP.
    pub cov: CovMlpConfig,
    /// The state-independent covariance ablation.
    pub global_cov: GlobalCovConfig,
    /// IBRL's BC policy.
    pub bc: BcPolicyConfig,
}

impl NetsConfig {
    /// The given preset.
    pub fn preset(preset: Preset, obs_dim: usize, action_dim: usize) -> Self {
        match preset {
            Preset::Paper => Self::paper(obs_dim, action_dim),
            Preset::Cpu => Self::cpu(obs_dim, action_dim),
        }
    }

    /// The official DGN / RLPD sizes (`dgn_robomimic` state configs):
    /// * actor 3×1024, dropout 0 (RLPD/DGN/RFT; IBRL's actor uses 0.5 — set it with
    ///   `actor.with_dropout(0.5)`);
    /// * critic: 5 members, 3×1024, LayerNorm;
    /// * covariance MLP 2×128, dropout 0.5; global covariance `randn/√d` init;
    /// * BC policy 3×1024, dropout 0 (the DGN fork; upstream IBRL 0.5).
    pub fn paper(obs_dim: usize, action_dim: usize) -> Self {
        Self::new(
            ActorConfig::new(obs_dim, action_dim),
            CriticEnsembleConfig::new(obs_dim, action_dim),
            CovMlpConfig::new(obs_dim, action_dim),
            GlobalCovConfig::new(action_dim),
            BcPolicyConfig::new(obs_dim, action_dim),
        )
    }

    /// [`paper`](Self::paper) with the actor, critic and BC widths cut from 1024 to 256 (depth,
    /// ensemble size, LayerNorm, dropout and the covariance model unchanged).
    ///
    /// Why 256: a DGN/RLPD run does 2.5 critic updates and 0.5 actor updates per env step (5
    /// critic updates + 1 actor update every 2 steps, batch 256). Measured with
    /// `examples/net_step_time.rs` on the 2-core shared dev machine (burn Flex, best of several
    /// interleaved runs; co-tenant load inflates them by up to ~1.5×):
    ///
    /// | preset | critic params | critic step | actor step | learning per env step | 20 k env steps |
    /// |---|---|---|---|---|---|
    /// | `paper` (1024) | 10.8 M | ≈ 370 ms | ≈ 340 ms | ≈ 1.1 s | ≈ 6 h |
    /// | `cpu` (256) | 0.74 M | ≈ 30 ms | ≈ 20 ms | ≈ 85 ms | ≈ 30 min |
    ///
    /// (actor step through a frozen `critic.valid()` copy, see the critic's tests; the
    /// simulator's own time comes on top). So a Lift run of 10–20 k env steps fits in tens of
    /// minutes at 256, and in hours at 1024. The hidden layers shrink 16× in multiply-adds but
    /// the step only ~12×: at 256 a third of the critic step is the three LayerNorms, which
    /// burn's autodiff runs as ~10 unfused element-wise ops each. 256 is also the hidden width
    /// RLPD itself uses (and the DGN Adroit code's 3×256). The optional `x86-v4` feature
    /// (AVX-512 gemm kernels) gave another 10–25 % here. The covariance MLP is already small
    /// (2×128, refit every 1000 steps) and keeps the paper size so the noise model is the
    /// method's own.
    pub fn cpu(obs_dim: usize, action_dim: usize) -> Self {
        const WIDTH: usize = 256;
        let mut nets = Self::paper(obs_dim, action_dim);
        nets.actor.hidden = WIDTH;
        nets.critic.hidden = WIDTH;
        nets.bc.hidden = WIDTH;
        nets
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::Module;
    use burn::tensor::Device;

    #[test]
    fn paper_preset_is_the_official_sizes() {
        let p = NetsConfig::preset(Preset::Paper, 57, 7);
        assert_eq!((p.actor.hidden, p.actor.num_layers, p.actor.dropout), (1024, 3, 0.0));
        assert_eq!((p.critic.members, p.critic.hidden, p.critic.num_layers), (5, 1024, 3));
        assert!(p.critic.layer_norm);
        assert_eq!((p.cov.hidden, p.cov.num_layers, p.cov.dropout), (128, 2, 0.5));
        assert_eq!((p.bc.hidden, p.bc.num_layers, p.bc.dropout), (1024, 3, 0.0));
        assert_eq!(p.global_cov.initializer, None);
        assert_eq!(p.actor.initializer, torch_default_init());
    }

    #[test]
    fn cpu_preset_only_narrows_the_big_nets() {
        let c = NetsConfig::preset(Preset::Cpu, 57, 7);
        let p = NetsConfig::paper(57, 7);
        assert_eq!((c.actor.hidden, c.critic.hidden, c.bc.hidden), (256, 256, 256));
        assert_eq!(c.cov, p.cov);
        assert_eq!(c.global_cov, p.global_cov);
        assert_eq!((c.critic.members, c.critic.num_layers, c.actor.num_layers), (5, 3, 3));
        // 5·(64·256 + 2·256² + 256) + 5·4 + 3·2·256
        assert_eq!(c.critic.num_params(), 740_116);
        let dev = Device::flex();
        assert_eq!(c.critic.init(&dev).num_params(), 740_116);
        assert_eq!(c.actor.init(&dev).num_params(), c.actor.num_params());
    }

    #[test]
    fn configs_round_trip_through_json() {
        let mut c = NetsConfig::cpu(69, 7);
        c.actor = c.actor.with_dropout(0.5);
        let json = burn::config::config_to_json(&c);
        let back = NetsConfig::load_binary(json.as_bytes()).unwrap();
        assert_eq!(back, c);
        assert!(json.contains("\"dropout\": 0.5"), "{json}");
        assert_eq!(Preset::parse("cpu"), Ok(Preset::Cpu));
        assert_eq!(Preset::Paper.name(), "paper");
        let e = Preset::parse("gpu").unwrap_err();
        assert!(e.contains("\"gpu\"") && e.contains("paper, cpu"), "{e}");
    }
}
