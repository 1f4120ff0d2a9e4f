//! dgn-core: Data-Guided Noise (DGN) and its baselines for sample-efficient RL from a few expert
//! demonstrations. This crate knows nothing of MuJoCo; environments plug in through [`Env`].
//!
//! * [`mvn`]: the multivariate normal `N(μ, L Lᵀ)` built from raw network outputs (paper §3.2),
//!   with a hand-written forward substitution and plain-`f64` references.
//! * [`nets`]: the actor, the batched critic ensemble, the DGN covariance MLP and its global
//!   ablation, the BC policy, and the `paper` / `cpu` size presets, as burn 0.22 modules.

pub mod env;
pub mod mvn;
pub mod nets;

pub use env::{Env, Step};
pub use mvn::MultivariateNormal;
