//! dgn-core: Data-Guided Noise (DGN) and its baselines for sample-efficient RL from a few expert
//! demonstrations. This crate knows nothing of MuJoCo; environments plug in through [`Env`].

pub mod env;

pub use env::{Env, Step};
