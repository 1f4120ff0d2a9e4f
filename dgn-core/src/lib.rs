//! dgn-core: Data-Guided Noise (DGN) and its baselines for sample-efficient RL from a few expert
//! demonstrations. This crate knows nothing of MuJoCo; environments plug in through [`Env`].
//!
//! Where the paper's §3 lives:
//!
//! | paper | file |
//! |---|---|
//! | eq. 1 / eq. 3, `aₜ = π_θ(sₜ) + εₜ` | [`exploration`] |
//! | §3.2, `Σ_φ = A_φ A_φᵀ` from raw outputs, the Gaussian log-density | [`mvn`] |
//! | §3.2, the covariance network | [`nets`] (`CovMlp`, `GlobalCov`) |
//! | eq. 2, the NLL fit every 1000 steps; eq. 3's sampling; §3.4 shut-off | [`dgn`] |
//! | the RLPD/TD3 base DGN modifies | [`td3`], [`replay`] |
//! | the training loop, evaluation, checkpoints | [`train`] |
//!
//! * [`mvn`]: the multivariate normal `N(μ, L Lᵀ)` built from raw network outputs, with a
//!   hand-written forward substitution and plain-`f64` references.
//! * [`nets`]: the actor, the batched critic ensemble, the DGN covariance MLP and its global
//!   ablation, the BC policy, and the `paper` / `cpu` size presets, as burn 0.22 modules.
//! * [`config`]: every hyper-parameter as a serde field with the official default.

pub mod config;
pub mod dgn;
pub mod env;
pub mod exploration;
pub mod mvn;
pub mod nets;
pub mod polyak;
pub mod replay;
pub mod rng;
pub mod td3;
pub mod tensors;
pub mod train;
pub mod trajectory;

/// The burn version the nets are built with, for callers that touch modules or devices.
pub use burn;
pub use config::{Algo, Preset, TrainConfig};
pub use env::{Env, Step};
pub use mvn::MultivariateNormal;
pub use trajectory::Trajectory;

/// `n`, or the machine's available parallelism for 0.
pub fn threads(n: usize) -> usize {
    if n > 0 {
        n
    } else {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    }
}

/// Sizes the global rayon pool the tensor backend runs on. Only the first call in a process
/// takes effect; returns whether this one did.
pub fn set_threads(n: usize) -> bool {
    rayon::ThreadPoolBuilder::new().num_threads(threads(n)).build_global().is_ok()
}
